// Runs dobc's reference rows in the WebAssembly module given as argument and prints one line
// per row, as the firmware does over semihosting (`cargo xtask embedded` reads them), plus the
// wall-clock time per row (informative only: it includes the plant and varies with the machine).
// Exits 0 when every observer settled, 1 otherwise.
import { readFileSync } from 'node:fs';

const bytes = readFileSync(process.argv[2]);
const { instance } = await WebAssembly.instantiate(bytes, {});
const x = instance.exports;
console.log(`core wasm32 (node ${process.version}); module ${bytes.length} bytes`);
let ok = true;
for (let i = 0; i < x.rows(); i++) {
  const t0 = process.hrtime.bigint();
  const status = x.run_row(i);
  const ns = Number(process.hrtime.bigint() - t0);
  const line = new TextDecoder().decode(new Uint8Array(x.memory.buffer, x.report_ptr(), x.report_len()));
  if (status === 2) {
    console.log(`error row ${i}: construction failed`);
    ok = false;
    continue;
  }
  ok &&= status === 1;
  console.log(`row ${line} wall_ns_per_row=${ns}`);
}
console.log(ok ? 'done: all settled' : 'done: FAILED');
process.exit(ok ? 0 : 1);
