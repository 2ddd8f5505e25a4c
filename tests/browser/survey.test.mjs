// The survey as participants meet it, in a real browser: headless Chromium driven by
// playwright-core through two whole participants (the start page, every pair with both videos
// played and seeked, the answers, the back button and reload, the thanks page; a second
// participant who leaves and resumes), then `survey analyse` counts what was recorded.
//
//   node tests/browser/survey.test.mjs --lipmotion build/lipmotion --source . --work /tmp/dir
//
// Exit 0 passed, 1 failed, 77 skipped (no chromium, or playwright-core not installed and not
// installable offline), which CTest reports as a skip.
import { spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync, writeFileSync, copyFileSync, rmSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

import { args, check, chromiumFlags, failures, loadPlaywright, skip, startServer, stopServer } from './harness.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const lipmotion = path.resolve(args.lipmotion ?? 'build/lipmotion');
const source = path.resolve(args.source ?? path.join(here, '..', '..'));
const work = path.resolve(args.work ?? path.join('/tmp', `lipmotion-browser-${process.pid}`));
const chromium = args.chromium ?? '/usr/bin/chromium';
const methods = ['real', 'dpds', 'slds', 'brand'];
const clips = ['bbie9s', 'bgwu8p'];
const pairs = 12;

function run(argv, what) {
  const result = spawnSync(lipmotion, argv, { encoding: 'utf8' });
  if (result.status !== 0) throw new Error(`${what} failed: ${result.stderr}`);
  return result.stdout;
}

// One short video (ten frames with sound) rendered from the embedded sample, copied for two clips
// and four methods, made into a test: what tests/survey/session_test.cpp uses.
function preparePool() {
  const pool = path.join(work, 'pool');
  mkdirSync(pool, { recursive: true });
  const sample = path.join(source, 'data', 'grid_s1');
  const lines = readFileSync(path.join(sample, 'tracks', 'bbie9s.track.csv'), 'utf8').split('\n');
  const kept = [];
  let rows = 0;
  for (const line of lines) {
    kept.push(line);
    if (/^[0-9]/.test(line) && ++rows === 10) break;
  }
  const track = path.join(work, 'short.track.csv');
  writeFileSync(track, kept.join('\n') + '\n');
  const video = path.join(work, 'short.mp4');
  run(['--quiet', 'aam', 'render', track, '--aam', path.join(source, 'models', 'grid_s1', 'face.aam'), '--audio',
       path.join(sample, 'video', 'bbie9s.mpg'), '-o', video], 'aam render');
  for (const clip of clips) for (const method of methods) copyFileSync(video, path.join(pool, `${clip}.${method}.mp4`));
  const test = path.join(work, 'survey.json');
  run(['survey', 'prepare', pool, '-o', test, '--seed', '11', '--methods', methods.join(',')], 'survey prepare');
  return { test, videoBytes: readFileSync(video).length };
}

async function playAndSeek(page, id) {
  return page.evaluate(async (id) => {
    const video = document.getElementById(id);
    video.muted = true;
    const deadline = (ms) => new Promise((_, reject) => setTimeout(() => reject(new Error(`${id}: timed out`)), ms));
    const event = (name) => new Promise((resolve) => video.addEventListener(name, resolve, { once: true }));
    if (video.readyState < 1) await Promise.race([event('loadedmetadata'), deadline(10000)]);
    await Promise.race([video.play(), deadline(10000)]);
    await Promise.race([event('timeupdate'), deadline(10000)]);
    const played = video.currentTime;
    video.pause();
    const seeked = event('seeked');
    video.currentTime = video.duration / 2;
    await Promise.race([seeked, deadline(10000)]);
    return { played, duration: video.duration, at: video.currentTime, error: video.error ? video.error.code : null };
  }, id);
}

function choiceFor(pair) {
  return pair % 3 === 0 ? 'undecided' : pair % 2 === 1 ? 'left' : 'right';
}
const buttonOf = { left: 'The left video is real', right: 'The right video is real', undecided: 'I cannot decide' };

async function answer(page, pair, choice) {
  await Promise.all([page.waitForNavigation(), page.getByRole('button', { name: buttonOf[choice] }).click()]);
}

async function firstParticipant(browser, url) {
  const context = await browser.newContext();
  const page = await context.newPage();
  const statuses = [];
  page.on('response', (response) => statuses.push({ url: response.url(), status: response.status() }));
  await page.goto(url);
  check((await page.textContent('body')).includes('either real or artificial'), 'the start page has the instructions');
  await Promise.all([page.waitForNavigation(), page.getByRole('button', { name: 'Start the test' }).click()]);
  const token = page.url().match(/\/p\/([0-9a-f]{32})\/1$/)?.[1];
  check(token, `the start leads to pair 1 (${page.url()})`);
  for (let pair = 1; pair <= pairs; ++pair) {
    check(page.url().endsWith(`/p/${token}/${pair}`), `pair ${pair}'s URL (${page.url()})`);
    check((await page.textContent('.progress')) === `Pair ${pair} of ${pairs}`, `pair ${pair}'s heading`);
    for (const side of ['left', 'right']) {
      const played = await playAndSeek(page, side);
      check(played.error === null && played.played > 0 && played.duration > 0 && Math.abs(played.at - played.duration / 2) < 0.05,
            `pair ${pair}: the ${side} video played and seeked (${JSON.stringify(played)})`);
    }
    await answer(page, pair, choiceFor(pair));
    if (pair === 5) {
      // Back to the answered pair 5: the server sends the browser on to pair 6; a reload stays there.
      await page.goBack();
      check(page.url().endsWith(`/p/${token}/6`), `back after pair 5 returns to pair 6 (${page.url()})`);
      await page.reload();
      check((await page.textContent('.progress')) === `Pair 6 of ${pairs}`, 'a reload of pair 6 shows pair 6');
    }
  }
  check(page.url().endsWith(`/p/${token}/done`), `after pair ${pairs} the thanks page (${page.url()})`);
  check((await page.textContent('body')).includes(`All ${pairs} answers are recorded`), 'the thanks page');
  await page.goBack();
  check(page.url().endsWith(`/p/${token}/done`), `back from the thanks page stays there (${page.url()})`);
  await page.reload();
  check((await page.textContent('body')).includes('Thank you'), 'a reload of the thanks page');
  const videos = statuses.filter((s) => s.url.includes('/v/'));
  check(videos.length > 0 && videos.every((s) => s.status === 200 || s.status === 206), 'every video request was answered');
  check(videos.some((s) => s.status === 206), 'the browser fetched video ranges (206)');
  check(statuses.every((s) => s.status < 400), `no error statuses (${JSON.stringify(statuses.filter((s) => s.status >= 400))})`);
  await context.close();
  return token;
}

// Answers three pairs, leaves; the start page then offers to continue at pair 4, answered.
async function secondParticipant(browser, url, firstToken) {
  const context = await browser.newContext();
  const page = await context.newPage();
  await page.goto(url);
  await Promise.all([page.waitForNavigation(), page.getByRole('button', { name: 'Start the test' }).click()]);
  const token = page.url().match(/\/p\/([0-9a-f]{32})\/1$/)?.[1];
  check(token && token !== firstToken, 'the second participant has a token of their own');
  for (let pair = 1; pair <= 3; ++pair) await answer(page, pair, 'right');
  await page.goto(url);
  const resume = page.getByRole('link', { name: 'Continue where you left off' });
  check((await resume.getAttribute('href')) === `/p/${token}/4`, 'the start page offers to continue at pair 4');
  await Promise.all([page.waitForNavigation(), resume.click()]);
  check((await page.textContent('.progress')) === `Pair 4 of ${pairs}`, 'continuing shows pair 4');
  await answer(page, 4, 'undecided');
  await context.close();
}

async function main() {
  if (!existsSync(chromium)) skip(`${chromium} is not installed (scripts/setup installs it)`);
  const playwright = await loadPlaywright();
  rmSync(work, { recursive: true, force: true });
  mkdirSync(work, { recursive: true });
  const { test } = preparePool();
  const db = path.join(work, 'responses.sqlite');
  const { server, url } = startServer(lipmotion, ['survey', 'serve', test, '--db', db, '--port', '0'], 20);
  try {
    const address = await url;
    const browser = await playwright.chromium.launch({
      executablePath: chromium,
      headless: true,
      args: [...chromiumFlags, '--disable-gpu'],
    });
    try {
      const token = await firstParticipant(browser, address);
      await secondParticipant(browser, address, token);
    } finally {
      await browser.close();
    }
  } finally {
    check((await stopServer(server)) === 0, 'the server stopped cleanly on SIGTERM');
  }
  const report = path.join(work, 'report');
  run(['-q', 'survey', 'analyse', db, '-o', report, '--no-figures'], 'survey analyse');
  const analysed = JSON.parse(readFileSync(path.join(report, 'report.json'), 'utf8'));
  check(analysed.responses === pairs + 4, `${pairs + 4} answers recorded (${analysed.responses})`);
  check(analysed.participants.length === 2, 'two participants');
  check(analysed.participants[0].answered === pairs && analysed.participants[1].answered === 4, 'their answer counts');
  // Participant 1: pairs 1 5 7 11 left, 2 4 8 10 right, 3 6 9 12 undecided; participant 2: 3 right, 1 undecided.
  check(analysed.sides.left === 4 && analysed.sides.right === 7 && analysed.sides.undecided === 5,
        `the sides chosen (${JSON.stringify(analysed.sides)})`);
  const csv = readFileSync(path.join(report, 'responses.csv'), 'utf8').trim().split('\n').slice(1);
  check(csv.every((row) => row.split(',')[7] !== ''), 'every answered pair was shown first');
  if (failures() === 0) rmSync(work, { recursive: true, force: true });
  console.log(failures() === 0 ? 'PASSED: two participants through headless Chromium' : `${failures()} checks failed (kept ${work})`);
  process.exit(failures() === 0 ? 0 : 1);
}

main().catch((error) => {
  console.error(`FAILED: ${error.stack ?? error}`);
  process.exit(1);
});
