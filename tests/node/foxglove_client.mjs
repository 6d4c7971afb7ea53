// An independent Foxglove WebSocket client (@foxglove/ws-protocol over the `ws` package) against
// cavemapd's viewer port: it checks the advertisement, subscribes to every channel, decodes what
// arrives by its schema (Foxglove's own JSON Schemas, @foxglove/schemas, checked with Ajv),
// unsubscribes, and sends bad requests and bad frames on a second connection, which must be
// answered with error statuses without dropping the first. Prints one JSON line; exit code 1
// with "failures" listed if anything was wrong.
//
//   node foxglove_client.mjs ws://127.0.0.1:PORT/ [TIMEOUT_MS]
import { createRequire } from "node:module";

const require = createRequire(import.meta.url);
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");
const Ajv = require("ajv");
const official = require("@foxglove/schemas/jsonschema");

const url = process.argv[2];
const timeout = Number(process.argv[3] || 30000);
const failures = [];
const fail = (m) => failures.push(m);
const expected = {
  "/map/points": "foxglove.PointCloud",
  "/map/slice": "foxglove.Grid",
  "/pose/scene": "foxglove.SceneUpdate",
  "/pose/track": "foxglove.SceneUpdate",
  "/pose/location": "foxglove.LocationFix",
  "/gps/location": "foxglove.LocationFix",
};
const ajv = new Ajv({ strict: false, allErrors: false });
const validators = {};
for (const name of new Set(Object.values(expected))) {
  validators[name] = ajv.compile(official[name.replace("foxglove.", "")]);
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
async function until(what, test, ms) {
  const end = Date.now() + ms;
  while (Date.now() < end) {
    if (test()) return true;
    await sleep(50);
  }
  fail(`timed out waiting for ${what}`);
  return false;
}

const result = { url, channels: {}, received: {}, statuses: [] };

// --- the well-behaved client ------------------------------------------------------------------
const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
let serverInfo = null;
let channels = null;
let closed = false;
const byChannel = {};  // channel id -> { topic, schemaName, count, lastTimestamp, sample }
const subToChannel = {};
client.on("serverInfo", (m) => { serverInfo = m; });
client.on("advertise", (list) => { channels = list; });
client.on("close", () => { closed = true; });
client.on("error", (e) => fail(`client error: ${e && e.message}`));
const decoder = new TextDecoder();
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const channelId = subToChannel[subscriptionId];
  if (channelId === undefined) return fail(`a message for unknown subscription ${subscriptionId}`);
  const c = byChannel[channelId];
  c.count++;
  c.lastAt = Date.now();
  let msg;
  try {
    msg = JSON.parse(decoder.decode(new Uint8Array(data.buffer, data.byteOffset, data.byteLength)));
  } catch (e) {
    return fail(`${c.topic}: message is not JSON: ${e.message}`);
  }
  const validate = validators[c.schemaName];
  if (!validate(msg)) {
    fail(`${c.topic}: does not fit ${c.schemaName}: ${ajv.errorsText(validate.errors)}`);
  }
  if (typeof timestamp !== "bigint" || timestamp <= 0n) fail(`${c.topic}: bad receive timestamp`);
  c.sample = msg;
});

await until("serverInfo and advertise", () => serverInfo && channels, timeout);
if (serverInfo) {
  result.server = serverInfo.name;
  if (!Array.isArray(serverInfo.capabilities)) fail("serverInfo has no capabilities array");
}
for (const ch of channels || []) {
  result.channels[ch.topic] = ch.schemaName;
  if (expected[ch.topic] !== ch.schemaName) fail(`${ch.topic}: schema ${ch.schemaName}, expected ${expected[ch.topic]}`);
  if (ch.encoding !== "json") fail(`${ch.topic}: encoding ${ch.encoding}`);
  if (ch.schemaEncoding !== "jsonschema") fail(`${ch.topic}: schemaEncoding ${ch.schemaEncoding}`);
  let schema = null;
  try { schema = JSON.parse(ch.schema); } catch (e) { fail(`${ch.topic}: the advertised schema is not JSON`); }
  if (schema) {
    const off = official[ch.schemaName.replace("foxglove.", "")];
    if (schema.title !== ch.schemaName) fail(`${ch.topic}: schema title ${schema.title}`);
    if (JSON.stringify([...schema.required].sort()) !== JSON.stringify([...off.required].sort())) {
      fail(`${ch.topic}: required fields ${schema.required} differ from Foxglove's ${off.required}`);
    }
  }
  byChannel[ch.id] = { topic: ch.topic, schemaName: ch.schemaName, count: 0 };
  subToChannel[client.subscribe(ch.id)] = ch.id;
}
for (const topic of Object.keys(expected)) if (!(topic in result.channels)) fail(`${topic} is not advertised`);
const count = (topic) => Object.values(byChannel).filter((c) => c.topic === topic).reduce((a, c) => a + c.count, 0);
await until("a map cloud, a slice, the ROV scene and a GPS fix",
  () => count("/map/points") > 0 && count("/map/slice") > 0 && count("/pose/scene") >= 3 && count("/gps/location") > 0, timeout);

// The cloud decodes: base64 data of point_stride bytes per point, x/y/z/occupancy floats.
const cloud = Object.values(byChannel).find((c) => c.topic === "/map/points");
if (cloud && cloud.sample) {
  const m = cloud.sample;
  const bytes = Buffer.from(m.data, "base64");
  const names = m.fields.map((f) => f.name);
  if (m.point_stride < 16 || bytes.length % m.point_stride !== 0) fail("cloud: data is not whole points");
  for (const n of ["x", "y", "z", "occupancy"]) if (!names.includes(n)) fail(`cloud: no ${n} field`);
  const points = bytes.length / m.point_stride;
  const off = m.fields.find((f) => f.name === "occupancy").offset;
  let bad = 0;
  for (let i = 0; i < points; i++) {
    const p = bytes.readFloatLE(i * m.point_stride + off);
    if (!(p > 0.5 && p <= 1.0)) bad++;
  }
  if (bad) fail(`cloud: ${bad} points with occupancy outside (0.5, 1]`);
  result.cloud_points = points;
}

// --- a misbehaving client on another connection ------------------------------------------------
const bad = new WebSocket(url, ["foxglove.sdk.v1", "foxglove.websocket.v1"]);
const badStatuses = [];
let badInfo = null, badClosed = false, badCloseCode = null;
bad.on("message", (data, isBinary) => {
  if (isBinary) return;
  const m = JSON.parse(data.toString());
  if (m.op === "serverInfo") badInfo = m;
  if (m.op === "status") badStatuses.push(m);
});
bad.on("close", (code) => { badClosed = true; badCloseCode = code; });
await until("the second connection", () => badInfo !== null, 10000);
result.second_protocol = bad.protocol;
if (bad.protocol !== "foxglove.sdk.v1") fail(`the server chose ${bad.protocol}, not foxglove.sdk.v1, which the client preferred`);
const abuse = [
  "this is not JSON",
  JSON.stringify({ op: "no-such-op" }),
  JSON.stringify({ notop: 1 }),
  JSON.stringify({ op: "subscribe", subscriptions: "all" }),
  JSON.stringify({ op: "subscribe", subscriptions: [{ id: 1, channelId: 999 }] }),
  JSON.stringify({ op: "subscribe", subscriptions: [{ id: -1, channelId: 1 }] }),
  JSON.stringify({ op: "subscribe", subscriptions: [{ id: 7, channelId: 3 }, { id: 7, channelId: 4 }] }),
  JSON.stringify({ op: "unsubscribe", subscriptionIds: [12345] }),
];
for (const a of abuse) bad.send(a);
bad.send(Buffer.from([0x01, 0, 0, 0, 0, 1, 2, 3]));  // client message data: no clientPublish
await until("a status for every bad request", () => badStatuses.length >= abuse.length + 1 - 1, 10000);
result.statuses = badStatuses.map((s) => s.message);
if (badClosed) fail("bad requests closed the connection that sent them");
const errorsSeen = badStatuses.filter((s) => s.level === 2).length;
if (errorsSeen < 7) fail(`only ${errorsSeen} error statuses for ${abuse.length + 1} bad requests`);
// The duplicate id subscribed channel 3 once: it still gets data (the connection works).
let badData = 0;
bad.on("message", (data, isBinary) => { if (isBinary && data[0] === 1) badData++; });
await until("data on the misbehaving connection's valid subscription", () => badData > 0, 10000);
// A frame over the server's limit (64 KiB) ends only that connection.
const before = count("/pose/scene");
bad.send("x".repeat(70 * 1024));
await until("the oversized frame to close its connection", () => badClosed, 10000);
result.oversized_close_code = badCloseCode;
await until("the first client to go on receiving", () => count("/pose/scene") > before + 2, 10000);
if (closed) fail("the well-behaved client was disconnected");

// --- unsubscribe --------------------------------------------------------------------------------
const sceneSub = Number(Object.keys(subToChannel).find((s) => byChannel[subToChannel[s]].topic === "/pose/scene"));
client.unsubscribe(sceneSub);
await sleep(500);
const afterUnsubscribe = count("/pose/scene");
await sleep(2000);
if (count("/pose/scene") !== afterUnsubscribe) fail("messages kept coming after unsubscribe");
if (count("/pose/location") + count("/gps/location") === 0) fail("no location fixes");

for (const c of Object.values(byChannel)) result.received[c.topic] = c.count;
result.failures = failures;
client.close();
console.log(JSON.stringify(result));
process.exit(failures.length ? 1 : 0);
