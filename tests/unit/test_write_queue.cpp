#include <gtest/gtest.h>

#include <string>

#include "cavemap/protocol/common/write_queue.hpp"

using cavemap::protocol::WriteQueue;

TEST(WriteQueue, OneWriteAtATimeInOrder) {
  WriteQueue<std::string> q(100);
  ASSERT_TRUE(q.push("a", 1));
  ASSERT_TRUE(q.push("bb", 2));
  const std::string* first = q.start_write();
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(*first, "a");
  EXPECT_TRUE(q.writing());
  EXPECT_EQ(q.start_write(), nullptr) << "a second write while one is under way";
  ASSERT_TRUE(q.push("ccc", 3));
  EXPECT_EQ(*first, "a") << "what is being written stays put while more is queued";
  EXPECT_EQ(q.bytes(), 6u);
  q.written();
  EXPECT_FALSE(q.writing());
  EXPECT_EQ(q.bytes(), 5u);
  EXPECT_EQ(*q.start_write(), "bb");
  q.written();
  EXPECT_EQ(*q.start_write(), "ccc");
  q.written();
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.start_write(), nullptr);
  EXPECT_EQ(q.bytes(), 0u);
}

TEST(WriteQueue, RefusesWhatWouldPassTheBoundAndKeepsWhatItHas) {
  WriteQueue<std::string> q(10);
  ASSERT_TRUE(q.push("12345678", 8));
  EXPECT_FALSE(q.push("abc", 3));
  EXPECT_EQ(q.bytes(), 8u);
  EXPECT_TRUE(q.push("ab", 2)) << "exactly the bound fits";
  EXPECT_EQ(q.bytes(), 10u);
  EXPECT_FALSE(q.push("", 1));
  // The item being written still counts until it is written.
  ASSERT_NE(q.start_write(), nullptr);
  EXPECT_FALSE(q.push("x", 1));
  q.written();
  EXPECT_TRUE(q.push("x", 1));
}

TEST(WriteQueue, AnItemLargerThanTheBoundNeverFits) {
  WriteQueue<std::string> q(4);
  EXPECT_FALSE(q.push("12345", 5));
  EXPECT_TRUE(q.empty());
  EXPECT_FALSE(q.push("huge", static_cast<std::size_t>(-1)));
  EXPECT_EQ(q.bytes(), 0u);
}

TEST(WriteQueue, ClearForgetsTheWriteUnderWay) {
  WriteQueue<std::string> q(100);
  ASSERT_TRUE(q.push("a", 1));
  ASSERT_NE(q.start_write(), nullptr);
  q.clear();
  EXPECT_FALSE(q.writing());
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.bytes(), 0u);
  q.written();  // a completion arriving after the close changes nothing
  EXPECT_EQ(q.bytes(), 0u);
  ASSERT_TRUE(q.push("b", 1));
  EXPECT_EQ(*q.start_write(), "b");
}
