// Decode every message of an MCAP with Foxglove's own stack; print per-topic counts as JSON.
// Usage: node foxglove_decode.mjs FILE.mcap   (run with NODE_PATH unset, from a directory
// whose node_modules holds the pinned packages of package.json)
import { open } from "node:fs/promises";
import { McapIndexedReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const handle = await open(process.argv[2], "r");
const readable = {
  size: async () => BigInt((await handle.stat()).size),
  read: async (offset, length) => {
    const buffer = new Uint8Array(Number(length));
    await handle.read(buffer, 0, Number(length), Number(offset));
    return buffer;
  },
};
const reader = await McapIndexedReader.Initialize({
  readable, decompressHandlers: await loadDecompressHandlers() });
const readers = new Map();
for (const [id, channel] of reader.channelsById) {
  const schema = reader.schemasById.get(channel.schemaId);
  if (schema.encoding !== "ros2msg" || channel.messageEncoding !== "cdr") {
    throw new Error(`${channel.topic}: unexpected encodings ${schema.encoding}/${channel.messageEncoding}`);
  }
  const text = new TextDecoder().decode(schema.data);
  readers.set(id, new MessageReader(parse(text, { ros2: true })));
}
const counts = {};
let first = {};
for await (const message of reader.readMessages()) {
  const channel = reader.channelsById.get(message.channelId);
  const decoded = readers.get(message.channelId).readMessage(message.data);
  counts[channel.topic] = (counts[channel.topic] ?? 0) + 1;
  if (!(channel.topic in first)) {
    first[channel.topic] = JSON.parse(JSON.stringify(decoded, (_, v) => typeof v === "bigint" ? String(v) : v));
  }
}
const metadata = [];
for await (const record of reader.readMetadata()) {
  metadata.push({ name: record.name, keys: [...record.metadata.keys()] });
}
const channelMetadata = {};
for (const channel of reader.channelsById.values()) {
  channelMetadata[channel.topic] = [...channel.metadata.keys()].sort();
}
await handle.close();
console.log(JSON.stringify({ profile: reader.header.profile, counts, first, metadata, channelMetadata }));
