// `lipmotion serve` as a visitor meets it, in headless Chromium driven by playwright-core: the
// page loads the face, a typed sentence is spoken and animated (the first sound and frame after
// the click, the frame rate, the mouth opening and closing), then the microphone (Chromium's
// fake device playing a GRID clip) drives the face live (phones recognised, the mouth-to-sound
// delay and the frame rate, measured in the page on its audio clock), and the clip uploaded through
// the form comes back as an MP4 and the exports.
//
//   node tests/browser/serve.test.mjs --lipmotion build/lipmotion --source . --work /tmp/dir
//        [--listen-seconds 8] [--screenshot docs/figures/serve.png] [--figures out.json]
//        [--serve-args '--plain --lag 5'] [--visitors 4] [--min-frame-rate 10] [--max-delay-median 300]
//        [--playout 0.95]
//
// With --visitors N, N pages listen at once and the server's resident memory is sampled every
// 10 s (figures.memory_kib) to show whether it grows.
//
// Exit 0 passed, 1 failed, 77 skipped (no chromium, or playwright-core not installed), which
// CTest reports as a skip.
import { spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

import { args, check as checkQuietly, chromiumFlags, failures, loadPlaywright, skip, startServer, stopServer } from './harness.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const lipmotion = path.resolve(args.lipmotion ?? 'build/lipmotion');
const source = path.resolve(args.source ?? path.join(here, '..', '..'));
const work = path.resolve(args.work ?? path.join('/tmp', `lipmotion-serve-browser-${process.pid}`));
const chromium = args.chromium ?? '/usr/bin/chromium';
const listenSeconds = Number(args['listen-seconds'] ?? 8);
const visitors = Number(args.visitors ?? 1);  // pages listening at once
// The page's frame rate and mouth-to-sound delay beyond which the test fails: looser than the
// targets (25 frames/s, a median of 150 ms), because the suite runs on shared, loaded cores where
// the page's own thread is late (the figures printed are what docs/SERVE.md reports). The
// server's own frame rate per visitor is held to the target.
const minFrameRate = Number(args['min-frame-rate'] ?? 10);
const maxDelayMedian = Number(args['max-delay-median'] ?? 300);
const minServerFrameRate = 24;
const check = (condition, what) => checkQuietly(condition, what, { quiet: false });
const clip = 'bbie9s';
const serveArgs = (args['serve-args'] ?? '').split(' ').filter((a) => a !== '');
// The page's playout quantile (app.js, PLAYOUT_QUANTILE), when not its own.
const pageQuery = args.playout ? `?playout=${Number(args.playout)}` : '';

// The GRID clip's sound as the WAV file Chromium's fake microphone plays (in a loop).
function microphoneWav() {
  const wav = path.join(work, `${clip}.wav`);
  const video = path.join(source, 'data', 'grid_s1', 'video', `${clip}.mpg`);
  const result = spawnSync('ffmpeg', ['-v', 'error', '-y', '-i', video, '-vn', '-ac', '1', '-ar', '48000', '-c:a', 'pcm_s16le', wav]);
  if (result.status !== 0) throw new Error(`ffmpeg could not make ${wav}: ${result.stderr}`);
  return wav;
}

const percentile = (values, p) => {
  const sorted = [...values].sort((a, b) => a - b);
  return sorted.length ? sorted[Math.min(sorted.length - 1, Math.floor(p * (sorted.length - 1)))] : NaN;
};

// Distinct frames drawn per second over the draw times in [from, to] (page milliseconds).
function frameRate(times, from, to) {
  const inside = times.filter((t) => t >= from && t <= to);
  return inside.length > 1 ? (inside.length - 1) / ((inside.at(-1) - inside[0]) / 1000) : 0;
}

async function typedText(page, figures) {
  await page.fill('#text', 'Bin blue at F two now, lay green by D four soon please.');  // ten words
  await page.click('#say');
  await page.waitForFunction(() => window.lipmotion.stats.done >= 1 && window.lipmotion.stats.firstFrameMs !== null, null,
                             { timeout: 20000 });
  await page.waitForTimeout(3500);  // the sentence plays out
  const s = await page.evaluate(() => window.lipmotion.stats);
  const openings = s.openings.slice(1);
  figures.text = {
    first_sound_ms: s.firstSoundMs, first_frame_ms: s.firstFrameMs, frames_received: s.framesReceived,
    frames_drawn: s.framesDrawn - 1, frame_rate: frameRate(s.drawTimes.slice(1), -Infinity, Infinity),
    opening_range_px: Math.max(...openings) - Math.min(...openings),
    draw_ms_median: percentile(s.drawMs, 0.5), draw_ms_p95: percentile(s.drawMs, 0.95),
  };
  console.log('typed text:', JSON.stringify(figures.text));
  check(s.errors.length === 0, `no error on the page (${s.errors.join('; ')})`);
  check(s.framesReceived > 50, `the sentence's frames arrived (${s.framesReceived})`);
  check(figures.text.frames_drawn > 0.3 * s.framesReceived, `they were drawn on the audio clock (${figures.text.frames_drawn})`);
  check(s.firstSoundMs < 1000 && s.firstFrameMs < 1000, `sound and face began soon after the click (${s.firstSoundMs.toFixed(0)} / ${s.firstFrameMs.toFixed(0)} ms)`);
  check(figures.text.frame_rate > minFrameRate, `the face moved at ${figures.text.frame_rate.toFixed(1)} frames/s (at least ${minFrameRate})`);
  check(figures.text.opening_range_px > 2, `the mouth opened and closed (${figures.text.opening_range_px.toFixed(1)} px)`);
}

// The recording uploaded through the page's form: its four downloads appear and the video is one.
async function upload(page, wav) {
  await page.setInputFiles('#file', wav);
  await page.click('#upload');
  await page.waitForFunction(() => document.querySelectorAll('#downloads a').length === 4, null, { timeout: 60000 });
  const links = await page.$$eval('#downloads a', (anchors) => anchors.map((a) => a.getAttribute('href')));
  check(links.some((l) => l.endsWith('/face.mp4')) && links.some((l) => l.endsWith('/cues.tsv')), `the downloads are offered (${links.join(' ')})`);
  const video = await page.evaluate(async (href) => {
    const reply = await fetch(href);
    const bytes = new Uint8Array(await reply.arrayBuffer());
    return { status: reply.status, type: reply.headers.get('content-type'), box: new TextDecoder().decode(bytes.slice(4, 8)) };
  }, links.find((l) => l.endsWith('/face.mp4')));
  check(video.status === 200 && video.type === 'video/mp4' && video.box === 'ftyp', `the animated video downloads as MP4 (${JSON.stringify(video)})`);
}

function residentKib(pid) {
  const status = readFileSync(`/proc/${pid}/status`, 'utf8');
  return Number(status.match(/VmRSS:\s+([0-9]+)/)[1]);
}

async function microphone(pages, figures, serverPid) {
  const before = await Promise.all(pages.map((page) => page.evaluate(() => window.lipmotion.stats.drawTimes.length)));
  await Promise.all(pages.map((page) => page.click('#mic')));
  await Promise.all(pages.map((page) => page.waitForFunction(() => window.lipmotion.stats.delays.length > 0, null, { timeout: 15000 })));
  const started = await Promise.all(pages.map((page) => page.evaluate(() => performance.now())));
  const receivedAtStart = await Promise.all(pages.map((page) => page.evaluate(() => window.lipmotion.stats.framesReceived)));
  const callbacksAtStart = await Promise.all(pages.map((page) => page.evaluate(() => window.lipmotion.stats.callbacks)));
  const memory = [];
  for (let waited = 0; waited < listenSeconds; waited += 10) {
    memory.push(residentKib(serverPid));
    await pages[0].waitForTimeout(Math.min(10, listenSeconds - waited) * 1000);
  }
  memory.push(residentKib(serverPid));
  // How far each page's audio clock (currentTime, on which the delays are read) runs ahead of the
  // sound its context is putting out at that moment (getOutputTimestamp), median of 50 readings:
  // a page whose clock runs further ahead reads every delay longer by as much.
  const clockLeads = await Promise.all(pages.map((page) => page.evaluate(async () => {
    const context = listening.context, leads = [];
    for (let k = 0; k < 50; ++k) {
      const stamp = context.getOutputTimestamp();
      leads.push((context.currentTime - stamp.contextTime - (performance.now() - stamp.performanceTime) / 1000) * 1000);
      await new Promise((resolve) => setTimeout(resolve, 7));
    }
    return leads.sort((a, b) => a - b)[25];
  })));
  const ended = await Promise.all(pages.map((page) => page.evaluate(() => performance.now())));
  const all = await Promise.all(pages.map((page) => page.evaluate(() => window.lipmotion.stats)));
  await Promise.all(pages.map((page) => page.click('#mic')));
  // The server's own account of each session (its done message): frames sent, audio received,
  // wall time and the visitor thread's CPU time recognising.
  const sessions = await Promise.all(pages.map(async (page) => {
    await page.waitForFunction(() => window.lipmotion.stats.sessions.length > 0, null, { timeout: 15000 });
    return page.evaluate(() => window.lipmotion.stats.sessions.at(-1));
  }));
  figures.microphone = all.map((s, k) => {
    const session = sessions[k];
    const openings = s.openings.slice(before[k]);
    const spoken = s.phones.filter((p) => p.decided_at !== undefined && p.phone !== 'SIL');
    const f = {
      seconds: (ended[k] - started[k]) / 1000, frame_rate: frameRate(s.drawTimes, started[k], ended[k]),
      frames_received_rate: (s.framesReceived - receivedAtStart[k]) / ((ended[k] - started[k]) / 1000),
      animation_callback_rate: (s.callbacks - callbacksAtStart[k]) / ((ended[k] - started[k]) / 1000),
      frames_drawn_late: s.delays.filter((d) => d > 2 * percentile(s.delays, 0.5)).length / Math.max(1, s.delays.length),
      server_frame_rate: session.frames / session.seconds, server_audio_per_second: session.audio_seconds / session.seconds,
      server_cpu_per_audio_second: session.cpu_seconds / session.audio_seconds,
      delay_ms_median: percentile(s.delays, 0.5), delay_ms_p95: percentile(s.delays, 0.95),
      arrival_ms_p05: percentile(s.arrivals, 0.05), arrival_ms_median: percentile(s.arrivals, 0.5),
      arrival_ms_p95: percentile(s.arrivals, 0.95),
      phones: spoken.length, opening_range_px: Math.max(...openings) - Math.min(...openings),
      draw_ms_median: percentile(s.drawMs, 0.5), draw_ms_p95: percentile(s.drawMs, 0.95),
      clock_lead_ms: clockLeads[k],
      send_lag_ms_median: percentile(s.sendLags, 0.5), send_lag_ms_p95: percentile(s.sendLags, 0.95),
      server_delay_ms_median: percentile(s.serverDelays, 0.5), server_delay_ms_p95: percentile(s.serverDelays, 0.95),
      clock_skew_ms: s.clockSkewMs, silent_ms: s.silentMs, silent_later_ms: s.silentLaterMs,
    };
    console.log(`microphone, visitor ${k + 1}:`, JSON.stringify(f));
    check(s.errors.length === 0, `no error on the page (${s.errors.join('; ')})`);
    check(spoken.length >= 5, `phones were recognised from the voice (${spoken.slice(0, 30).map((p) => p.phone).join(' ')})`);
    check(f.frame_rate > minFrameRate, `the face moved at ${f.frame_rate.toFixed(1)} frames/s (at least ${minFrameRate})`);
    check(f.opening_range_px > 2, `the mouth moved with the voice (${f.opening_range_px.toFixed(1)} px)`);
    check(f.delay_ms_p95 < 1000, `the mouth followed the voice within a second (p95 ${f.delay_ms_p95.toFixed(0)} ms)`);
    check(f.delay_ms_median <= maxDelayMedian, `the mouth's median delay behind the voice was ${f.delay_ms_median.toFixed(0)} ms (at most ${maxDelayMedian}; target 150)`);
    check(f.clock_skew_ms === 0, `the sound sent kept to the page's clock (${f.clock_skew_ms} ms off; ${f.silent_ms.toFixed(0)} ms of skipped quanta sent as silence)`);
    check(f.server_audio_per_second > 0.95, `the page sent the microphone in real time (${f.server_audio_per_second.toFixed(3)} s a second)`);
    check(f.server_frame_rate >= minServerFrameRate,
          `the server sent ${f.server_frame_rate.toFixed(1)} frames/s to this visitor (at least ${minServerFrameRate})`);
    return f;
  });
  figures.memory_kib = memory;
  console.log('server memory (KiB, every 10 s):', memory.join(' '));
}

async function main() {
  if (!existsSync(chromium)) skip(`${chromium} is not installed (scripts/setup installs it)`);
  const playwright = await loadPlaywright();
  rmSync(work, { recursive: true, force: true });
  mkdirSync(work, { recursive: true });
  const wav = microphoneWav();
  const { server, url } = startServer(lipmotion, ['serve', '--port', '0', ...serveArgs]);
  const figures = {};
  try {
    const address = await url;
    const browser = await playwright.chromium.launch({
      executablePath: chromium,
      headless: true,
      args: [...chromiumFlags, '--autoplay-policy=no-user-gesture-required', '--disable-background-timer-throttling',
             '--disable-renderer-backgrounding', '--disable-backgrounding-occluded-windows', '--use-fake-ui-for-media-stream',
             '--use-fake-device-for-media-stream', `--use-file-for-fake-audio-capture=${wav}`],
    });
    try {
      const pages = [];
      for (let k = 0; k < visitors; ++k) {
        const context = await browser.newContext({ viewport: { width: 1100, height: 620 } });
        await context.grantPermissions(['microphone'], { origin: address.replace(/\/$/, '') });
        const page = await context.newPage();
        page.on('pageerror', (error) => check(false, `a script error on the page: ${error.message}`));
        await page.goto(address + pageQuery);
        await page.waitForFunction(() => window.lipmotion && window.lipmotion.stats.ready, null, { timeout: 20000 });
        pages.push(page);
      }
      await typedText(pages[0], figures);
      if (args.screenshot) await pages[0].screenshot({ path: path.resolve(args.screenshot) });
      await microphone(pages, figures, server.pid);
      await upload(pages[0], wav);
    } finally {
      await browser.close();
    }
  } finally {
    check((await stopServer(server)) === 0, 'the server stopped cleanly on SIGTERM');
  }
  if (args.figures) writeFileSync(path.resolve(args.figures), JSON.stringify(figures, null, 2) + '\n');
  if (failures() === 0) rmSync(work, { recursive: true, force: true });
  console.log(failures() === 0 ? 'PASSED: typed text, the microphone and an upload through headless Chromium' : `${failures()} checks failed (kept ${work})`);
  process.exit(failures() === 0 ? 0 : 1);
}

main().catch((error) => {
  console.error(`FAILED: ${error.stack ?? error}`);
  process.exit(1);
});
