// Reads an MCAP file with @mcap/core's indexed reader (the one Foxglove uses), zstd chunks
// decompressed with fzstd, and prints what it holds as JSON: the compression of each chunk,
// the statistics, and per topic the schema, message count, first and last log time and the
// sha256 of its payloads in log-time order. Usage: node read_mcap.mjs FILE.mcap
import { createHash } from "node:crypto";
import { open } from "node:fs/promises";

import { McapIndexedReader } from "@mcap/core";
import { decompress } from "fzstd";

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
  readable,
  decompressHandlers: { zstd: (data, size) => decompress(data, new Uint8Array(Number(size))) },
});
const topics = {};
for (const [id, channel] of reader.channelsById) {
  const schema = reader.schemasById.get(channel.schemaId);
  topics[channel.topic] = {
    id,
    schema: schema.name,
    schemaEncoding: schema.encoding,
    messageEncoding: channel.messageEncoding,
    count: 0,
    first: null,
    last: null,
    hash: createHash("sha256"),
  };
}
const byId = new Map(Object.values(topics).map((t) => [t.id, t]));
for await (const message of reader.readMessages()) {
  const topic = byId.get(message.channelId);
  topic.count += 1;
  topic.first ??= message.logTime.toString();
  topic.last = message.logTime.toString();
  topic.hash.update(message.data);
}
const out = {
  profile: reader.header.profile,
  compression: [...new Set(reader.chunkIndexes.map((c) => c.compression))],
  messageCount: reader.statistics.messageCount.toString(),
  topics: Object.fromEntries(
    Object.entries(topics).map(([name, t]) => [
      name,
      { ...t, id: undefined, hash: t.hash.digest("hex") },
    ]),
  ),
};
console.log(JSON.stringify(out));
await handle.close();
