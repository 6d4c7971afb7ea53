// Reads MCAP files with the official TypeScript reader (@mcap/core), as proof that the files
// cavemap writes are valid MCAP. For each file, prints one JSON line: per topic, the message
// count, the byte total, a CRC-32 of the concatenated message data, and the log time range,
// read twice: streaming (every record, CRCs checked) and, for files with a Footer, through the
// index (McapIndexedReader). Exit code 1 if any file fails to read.
//
//   node check_mcap.mjs FILE.mcap ...
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { open, readFile } from "node:fs/promises";

const table = new Uint32Array(256);
for (let i = 0; i < 256; i++) {
  let c = i;
  for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  table[i] = c >>> 0;
}
function crcUpdate(crc, bytes) {
  let c = crc ^ 0xffffffff;
  for (let i = 0; i < bytes.length; i++) c = table[(c ^ bytes[i]) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

// crc: of the data concatenated in reading order; crc_sum: the sum of each message's CRC, which
// does not depend on the order (the indexed reader yields messages in log-time order).
function tally(topics, topic, msg) {
  const t =
    topics[topic] ??
    (topics[topic] = { count: 0, bytes: 0, crc: 0, crc_sum: 0, min_time: null, max_time: null });
  t.count++;
  t.bytes += msg.data.length;
  t.crc = crcUpdate(t.crc, msg.data);
  t.crc_sum += crcUpdate(0, msg.data);
  if (t.min_time === null || msg.logTime < t.min_time) t.min_time = msg.logTime;
  if (t.max_time === null || msg.logTime > t.max_time) t.max_time = msg.logTime;
}

function finish(topics) {
  for (const t of Object.values(topics)) {
    t.min_time = t.min_time.toString();
    t.max_time = t.max_time.toString();
  }
  return topics;
}

async function readStreaming(path) {
  const data = await readFile(path);
  const reader = new McapStreamReader({ validateCrcs: true });
  reader.append(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
  const channels = new Map();
  const topics = {};
  let messages = 0;
  let record;
  while ((record = reader.nextRecord()) !== undefined) {
    if (record.type === "Channel") channels.set(record.id, record);
    if (record.type === "Message") {
      messages++;
      tally(topics, channels.get(record.channelId).topic, record);
    }
  }
  return { messages, topics: finish(topics), done: reader.done() };
}

async function readIndexed(path) {
  const handle = await open(path, "r");
  try {
    const size = BigInt((await handle.stat()).size);
    const readable = {
      size: async () => size,
      read: async (offset, length) => {
        const buf = new Uint8Array(Number(length));
        await handle.read(buf, 0, Number(length), Number(offset));
        return buf;
      },
    };
    const reader = await McapIndexedReader.Initialize({ readable });
    const topics = {};
    let messages = 0;
    for await (const msg of reader.readMessages()) {
      messages++;
      tally(topics, reader.channelsById.get(msg.channelId).topic, msg);
    }
    return {
      messages,
      topics: finish(topics),
      chunks: reader.chunkIndexes.length,
      statistics_messages: reader.statistics ? Number(reader.statistics.messageCount) : null,
    };
  } finally {
    await handle.close();
  }
}

let failed = false;
for (const path of process.argv.slice(2)) {
  const out = { file: path };
  try {
    out.stream = await readStreaming(path);
    if (out.stream.done) {
      try {
        out.indexed = await readIndexed(path);
      } catch (e) {
        // A valid file without a summary is simply not indexed; anything else is a failure.
        if (!String(e && e.message).startsWith("File is not indexed")) throw e;
        out.indexed = null;
      }
    }
  } catch (e) {
    out.error = String(e && e.message ? e.message : e);
    failed = true;
  }
  console.log(JSON.stringify(out));
}
process.exit(failed ? 1 : 0);
