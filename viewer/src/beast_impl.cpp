// Beast's implementation, compiled once (BOOST_BEAST_SEPARATE_COMPILATION), as Asio's is
// (drivers/src/asio_impl.cpp): the files that include Beast see declarations only.
#include <boost/beast/src.hpp>
