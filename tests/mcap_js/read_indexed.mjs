// Open an MCAP file with @mcap/core's McapIndexedReader (the reader the Foxglove app uses),
// zstd chunks decompressed by @mcap/support, CRCs validated, and print as JSON the messages
// per topic, their total and the metadata record names. Exit 1 with the reader's message
// on stderr when it refuses the file. Usage: node read_indexed.mjs FILE
import { open } from "node:fs/promises";
import { McapIndexedReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers } from "@mcap/support";

const handle = await open(process.argv[2], "r");
try {
  const reader = await McapIndexedReader.Initialize({
    readable: new FileHandleReadable(handle),
    decompressHandlers: await loadDecompressHandlers(),
  });
  const topics = {};
  let total = 0;
  for await (const message of reader.readMessages({ validateCrcs: true })) {
    const topic = reader.channelsById.get(message.channelId).topic;
    topics[topic] = (topics[topic] ?? 0) + 1;
    total += 1;
  }
  const metadata = [];
  for await (const record of reader.readMetadata()) metadata.push(record.name);
  console.log(JSON.stringify({ topics, total, metadata }));
} catch (err) {
  console.error(`${process.argv[2]}: ${err.message}`);
  process.exitCode = 1;
} finally {
  await handle.close();
}
