// Watch a live view as Foxglove does: @foxglove/ws-protocol's client subscribes to every
// advertised channel and decodes each message with @foxglove/rosmsg2-serialization.
// Usage: node foxglove_live.mjs ws://127.0.0.1:PORT TIMEOUT_S
// Connects (retrying until the server is up), then prints JSON when the server closes
// the connection (the run ended) or TIMEOUT_S passed: per topic every message's log time
// and the SHA-256 of its bytes, the decoded messages of the loop topics, decode errors,
// and the time events.
import { createHash } from "node:crypto";
import wsProtocol from "@foxglove/ws-protocol";  // CommonJS: no named exports
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;

const [url, timeoutText] = process.argv.slice(2);
const deadline = Date.now() + Number(timeoutText) * 1000;
// foxglove-sdk's server accepts only foxglove.sdk.v1; the client library offers
// foxglove.websocket.v1 by default: offer both, as the Foxglove app does.
const SUBPROTOCOLS = ["foxglove.sdk.v1", FoxgloveClient.SUPPORTED_SUBPROTOCOL];
const DECODED_TOPICS = new Set(["/rlv/attitude", "/rlv/body_rate", "/rlv/guidance/command",
  "/rlv/torque_command", "/rlv/applied_torque", "/clock"]);
const plain = (value) => JSON.parse(JSON.stringify(value,
  (_, v) => (typeof v === "bigint" ? String(v) : ArrayBuffer.isView(v) ? Array.from(v) : v)));

const result = { subprotocol: null, serverName: null, channels: {}, messages: {}, decoded: {},
  decodeErrors: [], timeEvents: 0, firstTime: null, lastTime: null, closed: false };
const subscriptions = new Map();

let finished = false;
function finish() {
  if (finished) { return; }
  finished = true;
  // Exit once the pipe took it all: process.exit would cut a large write short.
  process.stdout.write(JSON.stringify(result), () => process.exit(0));
}
setTimeout(finish, Math.max(0, deadline - Date.now()));

function connect() {
  const ws = new WebSocket(url, SUBPROTOCOLS);
  ws.binaryType = "arraybuffer";
  let opened = false;
  ws.on("open", () => { opened = true; result.subprotocol = ws.protocol; });
  ws.on("error", () => { if (!opened) { setTimeout(connect, 100); } });
  ws.on("close", () => { if (opened) { result.closed = true; finish(); } });
  const client = new FoxgloveClient({ ws });
  client.on("serverInfo", (info) => { result.serverName = info.name;
    result.capabilities = info.capabilities; });
  client.on("advertise", (channels) => {
    for (const channel of channels) {
      result.channels[channel.topic] = { encoding: channel.encoding,
        schemaName: channel.schemaName, schemaEncoding: channel.schemaEncoding };
      let reader = null;
      try {
        reader = new MessageReader(parse(channel.schema, { ros2: true }));
      } catch (error) {
        result.decodeErrors.push(`${channel.topic}: schema: ${error}`);
      }
      subscriptions.set(client.subscribe(channel.id), { topic: channel.topic, reader });
    }
  });
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const { topic, reader } = subscriptions.get(subscriptionId);
    const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    (result.messages[topic] ??= []).push(
      [String(timestamp), createHash("sha256").update(bytes).digest("hex")]);
    try {
      const decoded = reader.readMessage(bytes);
      if (DECODED_TOPICS.has(topic)) { (result.decoded[topic] ??= []).push(plain(decoded)); }
    } catch (error) {
      result.decodeErrors.push(`${topic}: ${error}`);
    }
  });
  client.on("time", ({ timestamp }) => {
    result.timeEvents += 1;
    result.firstTime ??= String(timestamp);
    result.lastTime = String(timestamp);
  });
}
connect();
