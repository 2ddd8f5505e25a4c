// What the browser tests share: their command line, the skip and check reporting (exit 0 passed,
// 1 failed, 77 skipped, which CTest reports as a skip), playwright-core from this folder's
// node_modules (installed from the lock file, offline, when missing), a lipmotion server in the
// background that prints its URL, and Chromium's flags for a closed network.
import { spawn, spawnSync } from 'node:child_process';
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import readline from 'node:readline';

export const SKIP = 77;
const here = path.dirname(fileURLToPath(import.meta.url));

// --name value pairs.
export const args = Object.fromEntries(
  process.argv.slice(2).reduce((pairs, arg, k, all) => (arg.startsWith('--') ? [...pairs, [arg.slice(2), all[k + 1]]] : pairs), []));

export function skip(reason) {
  console.log(`SKIP: ${reason}`);
  process.exit(SKIP);
}

let failureCount = 0;
export const failures = () => failureCount;
export function check(condition, what, { quiet = true } = {}) {
  if (!condition) {
    failureCount += 1;
    console.error(`FAILED: ${what}`);
  } else if (!quiet) {
    console.log(`ok: ${what}`);
  }
}

export async function loadPlaywright() {
  const require = createRequire(path.join(here, 'package.json'));
  const installed = () => {
    try {
      return require.resolve('playwright-core');
    } catch {
      return null;
    }
  };
  if (!installed()) spawnSync('npm', ['ci', '--offline', '--no-audit', '--no-fund'], { cwd: here, stdio: 'inherit' });
  const entry = installed();
  if (!entry) skip('playwright-core is not installed (cd tests/browser && npm ci)');
  return (await import(entry)).default ?? (await import(entry));
}

// `lipmotion ARGV…` in the background; `url` resolves with the loopback URL it prints.
export function startServer(lipmotion, argv, seconds = 30) {
  const server = spawn(lipmotion, argv, { stdio: ['ignore', 'pipe', 'inherit'] });
  const lines = readline.createInterface({ input: server.stdout });
  const url = new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`the server printed no URL within ${seconds} s`)), seconds * 1000);
    lines.on('line', (line) => {
      const found = line.match(/http:\/\/127\.0\.0\.1:[0-9]+\//);
      if (found) {
        clearTimeout(timer);
        resolve(found[0]);
      }
    });
    server.on('exit', (code) => reject(new Error(`the server exited (${code}) before serving`)));
  });
  return { server, url };
}

// SIGTERM, then the exit code (SIGKILL after 15 s).
export function stopServer(server) {
  return new Promise((resolve) => {
    const timer = setTimeout(() => server.kill('SIGKILL'), 15000);
    server.on('exit', (code) => {
      clearTimeout(timer);
      resolve(code);
    });
    server.kill('SIGTERM');
  });
}

// The closed network refuses Chromium's own connections; these flags keep it to the test's.
// playwright-core gives every launch a fresh profile (its own --user-data-dir).
export const chromiumFlags = ['--headless', '--no-sandbox', '--disable-quic', '--no-first-run', '--disable-background-networking',
                              '--disable-component-update', '--disable-sync', '--disable-dev-shm-usage', '--mute-audio'];
