// The microphone's samples, 10 ms at a time as 16-bit PCM, with the audio clock's frame of the
// first sample of each block (the context runs at the 16 kHz the server takes).
class Capture extends AudioWorkletProcessor {
  constructor() {
    super();
    this.block = new Int16Array(160);
    this.filled = 0;
    this.first = 0;
  }
  process(inputs) {
    const channel = inputs[0] && inputs[0][0];
    if (!channel) return true;
    for (let k = 0; k < channel.length; ++k) {
      if (this.filled === 0) this.first = currentFrame + k;
      const v = Math.max(-1, Math.min(1, channel[k]));
      this.block[this.filled++] = v < 0 ? v * 32768 : v * 32767;
      if (this.filled === this.block.length) {
        this.port.postMessage({ first: this.first, samples: this.block.buffer }, [this.block.buffer]);
        this.block = new Int16Array(160);
        this.filled = 0;
      }
    }
    return true;
  }
}
registerProcessor('capture', Capture);
