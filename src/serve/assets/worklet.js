// The microphone's samples, 10 ms at a time as 16-bit PCM, with the audio clock's frame of the
// first sample of each block (the context runs at the 16 kHz the server takes). Sample n of the
// session is always the clock's frame first + n: render quanta the context skipped (it can jump
// ahead, e.g. while it starts) or rendered without input go out as silence, since the page reads
// each face frame's sound time from the clock and the server counts samples.
const BLOCK = 160;
const MAX_SILENT_MESSAGE = 200 * BLOCK;  // 2 s of silence at most in one message

class Capture extends AudioWorkletProcessor {
  constructor() {
    super();
    this.block = new Int16Array(BLOCK);
    this.filled = 0;
    this.first = 0;
    this.next = null;  // the clock's frame the next sample should have
    this.silent = 0;   // frames sent as silence so far
  }
  process(inputs) {
    if (this.next !== null && currentFrame > this.next) this.silence(currentFrame - this.next);
    this.next = currentFrame;
    const channel = inputs[0] && inputs[0][0];
    if (!channel) {
      this.silence(128);
    } else {
      for (let k = 0; k < channel.length; ++k) {
        const v = Math.max(-1, Math.min(1, channel[k]));
        this.take(currentFrame + k, v < 0 ? v * 32768 : v * 32767);
      }
    }
    this.next = currentFrame + 128;
    return true;
  }
  take(frame, sample) {
    if (this.filled === 0) this.first = frame;
    this.block[this.filled++] = sample;
    if (this.filled === BLOCK) this.post();
  }
  // `count` frames of silence from the frame this.next.
  silence(count) {
    let frame = this.next;
    this.silent += count;
    while (count > 0) {
      if (this.filled === 0 && count >= BLOCK) {
        const length = Math.min(MAX_SILENT_MESSAGE, count - (count % BLOCK));
        this.port.postMessage({ first: frame, silent: this.silent, samples: new Int16Array(length).buffer });
        frame += length;
        count -= length;
      } else {
        this.take(frame++, 0);
        --count;
      }
    }
  }
  post() {
    this.port.postMessage({ first: this.first, silent: this.silent, samples: this.block.buffer }, [this.block.buffer]);
    this.block = new Int16Array(BLOCK);
    this.filled = 0;
  }
}
registerProcessor('capture', Capture);
