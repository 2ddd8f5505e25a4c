// The page's microphone worklet (src/serve/assets/worklet.js) against its definition: sample n
// of the session is the audio clock's frame first + n, whatever the context skips; blocks of
// 160 samples; no message over 2 s of samples (the server's 64 KiB message bound).
//
//   node tests/serve/worklet_test.mjs [path/to/worklet.js]     (exit 0 passed, 1 failed)
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import vm from 'node:vm';

const here = path.dirname(fileURLToPath(import.meta.url));
const source = readFileSync(process.argv[2] ?? path.join(here, '..', '..', 'src', 'serve', 'assets', 'worklet.js'), 'utf8');
const QUANTUM = 128;

// A fresh worklet scope: the processor registered, its messages kept, the clock set by the test.
function makeCapture() {
  const scope = { currentFrame: 0, messages: [] };
  scope.AudioWorkletProcessor = class {
    constructor() { this.port = { postMessage: (message) => scope.messages.push(message) }; }
  };
  scope.registerProcessor = (name, processor) => { scope.registered = { name, processor }; };
  vm.createContext(scope);
  vm.runInContext(source, scope);
  assert.equal(scope.registered.name, 'capture');
  const capture = new scope.registered.processor();
  // One render quantum at `frame`: the signal's samples there, or no input at all.
  const render = (frame, signal) => {
    scope.currentFrame = frame;
    const channel = signal && Float32Array.from({ length: QUANTUM }, (_, k) => signal(frame + k));
    assert.equal(capture.process(channel ? [[channel]] : [[]]), true);
  };
  return { render, messages: scope.messages };
}

// What the server receives, laid end to end: checks that each message's first frame follows the
// last, and gives the samples with the clock frame of the first.
function received(messages) {
  const samples = [];
  for (const m of messages) {
    assert.equal(m.first, messages[0].first + samples.length, 'a message starts where the clock says');
    const block = new Int16Array(m.samples);
    assert.ok(block.length > 0 && block.length % 160 === 0 && block.length <= 32000, `a message of ${block.length} samples`);
    samples.push(...block);
  }
  return { first: messages[0].first, samples };
}

const ramp = (frame) => ((frame % 200) - 100) / 101;  // a distinct value per frame, within ±1
// The 16-bit sample of a frame's value, as the render quantum's float32 holds it.
const pcm = (frame) => {
  const v = Math.fround(ramp(frame));
  return Math.trunc(v < 0 ? v * 32768 : v * 32767);
};

const tests = {
  'contiguous quanta: 10 ms blocks of the input as it was'() {
    const { render, messages } = makeCapture();
    for (let q = 0; q < 25; ++q) render(q * QUANTUM, ramp);
    const { first, samples } = received(messages);
    assert.equal(first, 0);
    assert.equal(samples.length, 3200);  // 20 blocks of the 3,200 frames
    assert.ok(messages.every((m) => new Int16Array(m.samples).length === 160));
    samples.forEach((s, n) => assert.equal(s, pcm(n)));
    assert.equal(messages.at(-1).silent, 0);
  },
  'a jump of the clock inside a block is sent as silence, the later samples at their frames'() {
    const { render, messages } = makeCapture();
    render(0, ramp);
    const resumed = QUANTUM + 2688;  // the context skipped 21 quanta after its first one
    for (let q = 0; q < 30; ++q) render(resumed + q * QUANTUM, ramp);
    const { first, samples } = received(messages);
    assert.equal(first, 0);
    for (let n = 0; n < samples.length; ++n) {
      const expected = n < QUANTUM || n >= resumed ? pcm(n) : 0;
      assert.equal(samples[n], expected, `sample ${n}`);
    }
    assert.equal(messages.at(-1).silent, 2688);
  },
  'a quantum without input is silence'() {
    const { render, messages } = makeCapture();
    for (let q = 0; q < 20; ++q) render(q * QUANTUM, q === 3 || q === 4 ? null : ramp);
    const { samples } = received(messages);
    for (let n = 0; n < samples.length; ++n) {
      const silentQuantum = n >= 3 * QUANTUM && n < 5 * QUANTUM;
      assert.equal(samples[n], silentQuantum ? 0 : pcm(n), `sample ${n}`);
    }
    assert.equal(messages.at(-1).silent, 2 * QUANTUM);
  },
  'a long jump goes in messages of at most 2 s, and few of them'() {
    const { render, messages } = makeCapture();
    render(0, ramp);
    const resumed = QUANTUM + 10 * 16000 + 64;  // ten seconds skipped
    render(resumed, ramp);
    render(resumed + QUANTUM, ramp);
    const { samples } = received(messages);
    assert.ok(messages.length <= 10, `${messages.length} messages`);
    assert.equal(samples[resumed + 5], pcm(resumed + 5));
    assert.equal(samples[resumed - 1], 0);
  },
  'samples beyond ±1 are clipped'() {
    const { render, messages } = makeCapture();
    render(0, (frame) => (frame % 2 ? 3 : -3));
    render(QUANTUM, (frame) => (frame % 2 ? 3 : -3));
    const { samples } = received(messages);
    assert.deepEqual([samples[0], samples[1]], [-32768, 32767]);
  },
};

let failed = 0;
for (const [name, test] of Object.entries(tests)) {
  try {
    test();
    console.log(`ok: ${name}`);
  } catch (error) {
    failed += 1;
    console.error(`FAILED: ${name}: ${error.message}`);
  }
}
process.exit(failed ? 1 : 0);
