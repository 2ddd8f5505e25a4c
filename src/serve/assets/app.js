// The live page: the face model fetched once (/face.pack) and drawn here from each frame's
// parameters; sound and frames over one WebSocket (/live); typed text, the microphone, or an
// uploaded recording. Figures for the browser tests are kept in window.lipmotion.stats.
'use strict';

const $ = (id) => document.getElementById(id);
const stats = {
  ready: false, mode: null, clickAt: 0, firstSoundMs: null, firstFrameMs: null, framesReceived: 0, framesDrawn: 0,
  drawTimes: [], drawMs: [], delays: [], arrivals: [], openings: [], phones: [], errors: [], done: 0, sessions: [], callbacks: 0,
  sendLags: [], serverDelays: [], clockSkewMs: 0, silentMs: 0, silentLaterMs: 0,
};
window.lipmotion = { stats };

function showError(text) {
  stats.errors.push(text);
  $('error').textContent = text;
}
function status(text) { $('status').textContent = text; }

// ---- the face pack (src/serve/face_pack.hpp) ----
function readPack(buffer) {
  const magic = new TextDecoder().decode(new Uint8Array(buffer, 0, 8));
  if (magic !== 'LMFACE01') throw new Error('the face pack is not one this page reads');
  const length = new DataView(buffer).getUint32(8, true);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buffer, 12, length)));
  const base = 12 + length;
  const view = (Type, name) => new Type(buffer, base + header[name].offset, header[name].count);
  return {
    header, meanPoints: view(Float32Array, 'mean_points'), shapeBasis: view(Float32Array, 'shape_basis'),
    textureMean: view(Float32Array, 'texture_mean'), textureBasis: view(Int16Array, 'texture_basis'),
    pixels: view(Uint16Array, 'pixels'), picture: view(Uint8Array, 'picture'),
  };
}

// The affine map (a, b, c, d, e, f as canvas transforms take it) from triangle r to triangle d.
function affine(r, d) {
  const [x0, y0, x1, y1, x2, y2] = r;
  const det = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
  const solve = (v0, v1, v2) => {
    const p = ((v1 - v0) * (y2 - y0) - (v2 - v0) * (y1 - y0)) / det;
    const q = ((x1 - x0) * (v2 - v0) - (x2 - x0) * (v1 - v0)) / det;
    return [p, q, v0 - p * x0 - q * y0];
  };
  const [a, c, e] = solve(d[0], d[2], d[4]);
  const [b, dd, f] = solve(d[1], d[3], d[5]);
  return [a, b, c, dd, e, f];
}

// The face drawn into the canvas: the texture for the parameters in the reference frame, then
// each triangle of the mesh warped onto the picture (canvas 2D, clipped per triangle).
class Face {
  constructor(canvas, pack) {
    this.pack = pack;
    const h = pack.header;
    this.parameters = h.parameters;
    canvas.width = h.picture_width;
    canvas.height = h.picture_height;
    this.context = canvas.getContext('2d');
    this.picture = document.createElement('canvas');
    this.picture.width = h.picture_width;
    this.picture.height = h.picture_height;
    const pictureImage = new ImageData(h.picture_width, h.picture_height);
    for (let k = 0, n = h.picture_width * h.picture_height; k < n; ++k) {
      pictureImage.data[4 * k] = pack.picture[3 * k];
      pictureImage.data[4 * k + 1] = pack.picture[3 * k + 1];
      pictureImage.data[4 * k + 2] = pack.picture[3 * k + 2];
      pictureImage.data[4 * k + 3] = 255;
    }
    this.picture.getContext('2d').putImageData(pictureImage, 0, 0);
    this.reference = document.createElement('canvas');
    this.reference.width = h.reference_width;
    this.reference.height = h.reference_height;
    this.referenceContext = this.reference.getContext('2d');
    this.referenceImage = new ImageData(h.reference_width, h.reference_height);
    this.points = new Float32Array(pack.meanPoints.length);
    this.texture = new Float32Array(pack.textureMean.length);
    this.referenceTriangles = h.triangles.map((t) => t.flatMap((v) => h.reference_points[v]));
    // Each triangle's box in the reference frame (a pixel of margin): only that much is warped.
    this.referenceBoxes = this.referenceTriangles.map((r) => {
      const x0 = Math.max(0, Math.floor(Math.min(r[0], r[2], r[4])) - 1), y0 = Math.max(0, Math.floor(Math.min(r[1], r[3], r[5])) - 1);
      const x1 = Math.min(h.reference_width, Math.ceil(Math.max(r[0], r[2], r[4])) + 1);
      const y1 = Math.min(h.reference_height, Math.ceil(Math.max(r[1], r[3], r[5])) + 1);
      return [x0, y0, x1 - x0, y1 - y0];
    });
  }

  draw(parameters) {
    const started = performance.now();
    const { pack } = this;
    const points = this.points, texture = this.texture;
    points.set(pack.meanPoints);
    texture.set(pack.textureMean);
    const n = points.length, m = texture.length;
    for (let j = 0; j < this.parameters; ++j) {
      const c = parameters[j];
      if (c === 0) continue;
      for (let k = 0, at = j * n; k < n; ++k) points[k] += pack.shapeBasis[at + k] * c;
      const step = pack.header.texture_scales[j] * c;
      for (let k = 0, at = j * m; k < m; ++k) texture[k] += pack.textureBasis[at + k] * step;
    }
    const data = this.referenceImage.data, width = this.reference.width;
    for (let p = 0, count = pack.pixels.length / 2; p < count; ++p) {
      const at = 4 * (pack.pixels[2 * p + 1] * width + pack.pixels[2 * p]);
      data[at] = texture[3 * p];
      data[at + 1] = texture[3 * p + 1];
      data[at + 2] = texture[3 * p + 2];
      data[at + 3] = 255;
    }
    this.referenceContext.putImageData(this.referenceImage, 0, 0);
    const g = this.context;
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.drawImage(this.picture, 0, 0);
    pack.header.triangles.forEach((t, index) => {
      const d = t.flatMap((v) => [points[2 * v], points[2 * v + 1]]);
      // Each triangle's clip grown by half a pixel about its centre: no seams between triangles.
      const cx = (d[0] + d[2] + d[4]) / 3, cy = (d[1] + d[3] + d[5]) / 3;
      g.save();
      g.beginPath();
      for (let k = 0; k < 3; ++k) {
        const dx = d[2 * k] - cx, dy = d[2 * k + 1] - cy, r = Math.hypot(dx, dy) || 1;
        const x = d[2 * k] + (dx / r) * 0.5, y = d[2 * k + 1] + (dy / r) * 0.5;
        if (k === 0) g.moveTo(x, y); else g.lineTo(x, y);
      }
      g.closePath();
      g.clip();
      g.setTransform(...affine(this.referenceTriangles[index], d));
      const [bx, by, bw, bh] = this.referenceBoxes[index];
      g.drawImage(this.reference, bx, by, bw, bh, bx, by, bw, bh);
      g.restore();
    });
    stats.drawMs.push(performance.now() - started);
    if (stats.drawMs.length > 20000) stats.drawMs.splice(0, 10000);
    const [top, bottom] = pack.header.inner_lips;
    return Math.hypot(points[2 * bottom] - points[2 * top], points[2 * bottom + 1] - points[2 * top + 1]);
  }
}

// ---- the conversation with the server ----
let face = null, socket = null, hello = null;
let playback = null;             // AudioContext for speech from the server
let speech = null;               // the sentence being spoken: its clock and frames
let listening = null;            // the microphone session
const recentPhones = [];

function connect() {
  socket = new WebSocket(`ws://${location.host}/live`);
  socket.binaryType = 'arraybuffer';
  socket.onmessage = (event) => (typeof event.data === 'string' ? onText(JSON.parse(event.data)) : onBinary(event.data));
  socket.onclose = (event) => {
    if (event.reason) showError(`The connection closed: ${event.reason}.`);
    status('Disconnected; reload the page to talk again.');
    $('say').disabled = $('mic').disabled = true;
  };
}

function onText(message) {
  switch (message.type) {
    case 'hello':
      hello = message;
      stats.ready = true;
      status('Ready.');
      break;
    case 'speech':
      if (speech) speech.rate = message.rate;
      stats.speechMs = performance.now() - stats.clickAt;
      break;
    case 'phone':
      recentPhones.push(message.phone);
      stats.phones.push(message);
      if (recentPhones.length > 16) recentPhones.shift();
      $('phones').textContent = recentPhones.join(' ');
      break;
    case 'listening':
      if (listening) listening.accepted = true;
      status('Listening…');
      break;
    case 'done':
      stats.done += 1;
      if (message.audio_seconds !== undefined) stats.sessions.push(message);  // a microphone session's figures
      if (speech) speech.total = message.frames;
      break;
    case 'error':
      showError(message.message);
      break;
  }
}

function onBinary(buffer) {
  const view = new DataView(buffer);
  const kind = view.getUint8(0);
  if (kind === 1 && speech) playSound(view.getUint32(4, true), new Int16Array(buffer.slice(8)));
  if (kind === 2) {
    stats.framesReceived += 1;
    const index = view.getUint32(4, true);
    const parameters = new Float32Array(buffer.slice(8));
    if (speech) speech.frames.set(index, parameters);
    if (listening) onLiveFrame(index, parameters);
  }
}

// Sound on the playback clock: the first chunk starts a short moment after it arrives, the rest
// follow sample-exactly; frame k is drawn when that clock reaches k / fps.
function playSound(firstSample, samples) {
  if (speech.start === null) {
    speech.start = playback.currentTime + 0.05;
    stats.firstSoundMs = performance.now() - stats.clickAt + 50;
  }
  const buffer = playback.createBuffer(1, samples.length, speech.rate);
  const channel = buffer.getChannelData(0);
  for (let k = 0; k < samples.length; ++k) channel[k] = samples[k] / 32768;
  const source = playback.createBufferSource();
  source.buffer = buffer;
  source.connect(playback.destination);
  source.start(speech.start + firstSample / speech.rate);
  speech.end = Math.max(speech.end, speech.start + (firstSample + samples.length) / speech.rate);
}

function drawFrame(parameters) {
  const opening = face.draw(parameters);
  stats.framesDrawn += 1;
  stats.drawTimes.push(performance.now());
  stats.openings.push(opening);
  if (stats.drawTimes.length > 20000) stats.drawTimes.splice(0, 10000);
}

let lastFigures = 0;
function showFigures() {
  const now = performance.now();
  if (now - lastFigures < 500) return;
  lastFigures = now;
  const times = stats.drawTimes.filter((t) => t > now - 2000);
  $('fps').textContent = times.length > 1 ? `${((times.length - 1) / ((times.at(-1) - times[0]) / 1000)).toFixed(1)} frames/s` : '–';
  if (stats.firstSoundMs !== null && stats.firstFrameMs !== null)
    $('first').textContent = `${stats.firstSoundMs.toFixed(0)} ms / ${stats.firstFrameMs.toFixed(0)} ms after the click`;
  const recent = stats.delays.slice(-50);
  if (recent.length) $('delay').textContent = `${(recent.reduce((a, b) => a + b, 0) / recent.length).toFixed(0)} ms`;
}

function animate() {
  stats.callbacks += 1;  // the page's animation callbacks: how often it could draw
  if (speech && speech.start !== null) {
    const index = Math.floor((playback.currentTime - speech.start) * hello.fps);
    if (index >= 0 && index !== speech.drawn && speech.frames.has(index)) {
      drawFrame(speech.frames.get(index));
      if (stats.firstFrameMs === null) stats.firstFrameMs = performance.now() - stats.clickAt;
      speech.drawn = index;
      speech.frames.delete(index - 1);
    }
    if (playback.currentTime > speech.end + 0.2 && speech.total !== null) speech = null;
  }
  if (listening && listening.first !== null) drawLive();
  showFigures();
  requestAnimationFrame(animate);
}

async function say() {
  $('error').textContent = '';
  if (listening) await stopListening();
  stats.clickAt = performance.now();
  stats.firstSoundMs = stats.firstFrameMs = null;
  stats.mode = 'text';
  await playback.resume();
  speech = { rate: 22050, start: null, end: 0, frames: new Map(), drawn: -1, total: null };
  socket.send(JSON.stringify({ type: 'say', text: $('text').value, voice: $('voice').value }));
}

// The microphone at 16 kHz through the worklet; frame k shows the face for the sound that was
// at the capture clock's (first sample + k / fps) and is drawn as soon as it arrives.
async function startListening() {
  $('error').textContent = '';
  stats.mode = 'microphone';
  const stream = await navigator.mediaDevices.getUserMedia({
    audio: { echoCancellation: false, noiseSuppression: false, autoGainControl: false, channelCount: 1 } });
  const context = new AudioContext({ sampleRate: hello.sample_rate, latencyHint: 'interactive' });
  await context.audioWorklet.addModule('/worklet.js');
  const source = context.createMediaStreamSource(stream);
  const capture = new AudioWorkletNode(context, 'capture');
  listening = { stream, context, capture, accepted: false, first: null, frames: new Map(), drawn: -1, delay: 0.2, samplesSent: 0 };
  capture.port.onmessage = ({ data }) => {
    if (!listening || !listening.accepted || socket.readyState !== WebSocket.OPEN) return;
    if (listening.first === null) listening.first = data.first;
    socket.send(data.samples);
    noteSent(data);
  };
  source.connect(capture);
  socket.send(JSON.stringify({ type: 'listen' }));
  $('mic').textContent = 'Stop the microphone';
}

// The microphone's figures: how far the samples sent run behind the clock (none: the worklet
// keeps sample n at the clock's frame first + n), the silence it filled in for render quanta the
// context skipped (in all, and after the first block sent), and how late a block leaves after its
// last sample's time on the clock.
function noteSent(data) {
  const rate = hello.sample_rate;
  if (listening.samplesSent === 0) listening.silentAtFirst = data.silent;
  stats.clockSkewMs = Math.max(stats.clockSkewMs, Math.abs(data.first - listening.first - listening.samplesSent) / rate * 1000);
  listening.samplesSent += data.samples.byteLength / 2;
  stats.silentMs = (data.silent / rate) * 1000;
  stats.silentLaterMs = ((data.silent - listening.silentAtFirst) / rate) * 1000;
  stats.sendLags.push((listening.context.currentTime - (data.first + data.samples.byteLength / 2) / rate) * 1000);
  if (stats.sendLags.length > 40000) stats.sendLags.splice(0, 20000);
}

// A live frame is drawn at its sound's time plus the playout delay: this quantile of the last
// frames' arrival delays, so that the face moves at an even frame rate although frames arrive
// unevenly; a frame later than that is drawn as soon as it arrives. (`?playout=0.95` on the
// page's address trades delay for evenness.)
const PLAYOUT_QUANTILE = Number(new URLSearchParams(location.search).get('playout') ?? 0.5);
function onLiveFrame(index, parameters) {
  if (listening.first === null) return;
  const arrival = (listening.context.currentTime - soundTime(index)) * 1000;
  stats.arrivals.push(arrival);
  // The server's delay as the page sees it, whatever its clock: the sound sent beyond the frame's.
  stats.serverDelays.push((listening.samplesSent / hello.sample_rate - index / hello.fps) * 1000);
  const recent = stats.arrivals.slice(-100).sort((a, b) => a - b);
  listening.delay = Math.min(0.5, Math.max(0.04, recent[Math.floor(PLAYOUT_QUANTILE * (recent.length - 1))] / 1000));
  listening.frames.set(index, parameters);
}

function soundTime(index) {
  return (listening.first + (index / hello.fps) * hello.sample_rate) / hello.sample_rate;
}

function drawLive() {
  const now = listening.context.currentTime;
  let pick = null;
  for (let k = listening.drawn + 1; listening.frames.has(k) && soundTime(k) + listening.delay <= now; ++k) pick = k;
  if (pick === null) return;
  drawFrame(listening.frames.get(pick));
  stats.delays.push((now - soundTime(pick)) * 1000);
  for (let k = listening.drawn + 1; k <= pick; ++k) listening.frames.delete(k);
  listening.drawn = pick;
}

async function stopListening() {
  const session = listening;
  listening = null;
  socket.send(JSON.stringify({ type: 'stop' }));
  session.stream.getTracks().forEach((track) => track.stop());
  await session.context.close();
  $('mic').textContent = 'Use the microphone';
  status('Ready.');
}

async function upload() {
  const file = $('file').files[0];
  if (!file) return showError('Choose a recording first.');
  $('error').textContent = '';
  status('Animating the recording…');
  const reply = await fetch('/upload', { method: 'POST', body: file });
  const text = await reply.text();
  if (!reply.ok) {
    status('Ready.');
    let message = text.trim();
    try { message = JSON.parse(text).error; } catch { /* a plain refusal */ }
    return showError(message);
  }
  const result = JSON.parse(text);
  $('downloads').replaceChildren(...Object.entries(result.files).map(([name, url]) => {
    const link = document.createElement('a');
    link.href = url;
    link.download = name;
    link.textContent = name;
    link.style.marginRight = '1em';
    return link;
  }));
  status('The recording is animated: download what you need.');
}

async function start() {
  try {
    const reply = await fetch('/face.pack');
    if (!reply.ok) throw new Error(`the face model could not be loaded (${reply.status})`);
    face = new Face($('face'), readPack(await reply.arrayBuffer()));
    face.draw(new Float32Array(face.parameters));
  } catch (error) {
    showError(`The face cannot be shown: ${error.message}.`);
    return;
  }
  $('say').onclick = () => say().catch((error) => showError(error.message));
  $('mic').onclick = () => (listening ? stopListening() : startListening()).catch((error) => showError(`The microphone: ${error.message}`));
  $('upload').onclick = () => upload().catch((error) => showError(error.message));
  // Made now (suspended until the first click resumes it), so that the click does not wait for it.
  playback = new AudioContext({ latencyHint: 'interactive' });
  connect();
  requestAnimationFrame(animate);
}

start();
