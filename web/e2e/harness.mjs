// What every browser test of the page shares: its arguments (--cli, --make-take,
// --data, --out), skipping (exit 77, ctest's "skipped") only when Chromium or
// playwright-core is missing, running the program, serving an index, launching
// headless Chromium, polling the page (its CSP forbids waitForFunction's string
// evaluation), screenshots, and stopping every program it started, also on failure.
import { spawn, spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, rmSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';
import assert from 'node:assert/strict';

const arg = (name) => { const i = process.argv.indexOf(name); return i > 0 ? process.argv[i + 1] : undefined; };
export const cli = arg('--cli'), makeTake = arg('--make-take'), data = arg('--data'), out = arg('--out');
export const repo = path.join(path.dirname(new URL(import.meta.url).pathname), '..', '..');

const chromiumPath = process.env.PUPPETSEARCH_CHROMIUM || '/usr/bin/chromium';
if (!existsSync(chromiumPath)) { console.log(`SKIP: no Chromium at ${chromiumPath}`); process.exit(77); }
let chromium;
try {
  const require = createRequire(path.join(repo, 'web', 'package.json'));
  ({ chromium } = require('playwright-core'));
} catch { console.log('SKIP: playwright-core is not installed (run scripts/setup.sh)'); process.exit(77); }

rmSync(out, { recursive: true, force: true });
mkdirSync(out, { recursive: true });

// Runs a program to its end; fails the test on a non-zero exit. Its stdout.
export const run = (cmd, args) => {
  const r = spawnSync(cmd, args, { encoding: 'utf8' });
  assert.equal(r.status, 0, `${cmd} ${args.join(' ')}: ${r.stderr}`);
  return r.stdout;
};

const children = [];
const contexts = [];
const stopAll = () => { for (const c of children) if (c.exitCode === null && c.signalCode === null) c.kill('SIGKILL'); };
process.on('exit', stopAll);

// Starts `puppetsearch args...` and resolves once its stdout matches `pattern`.
export const start = (args, pattern) => {
  const child = spawn(cli, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  children.push(child);
  let text = '';
  child.stderr.on('data', (chunk) => { text += chunk; });
  return new Promise((resolve, reject) => {
    child.stdout.on('data', (chunk) => { text += chunk; const m = text.match(pattern); if (m) resolve({ child, match: m }); });
    child.on('exit', (code) => reject(new Error(`${args[0]} exited with ${code}: ${text}`)));
    setTimeout(() => reject(new Error(`${args[0]} said nothing matching ${pattern} in 30 s: ${text}`)), 30000).unref();
  });
};

// An index of the given clips or folders (under the data folder), with CMU's trial
// descriptions or the descriptions file given; its path.
export const importIndex = (name, inputs, descriptions = path.join(data, 'cmu/index.tsv')) => {
  const db = path.join(out, name);
  run(cli, ['import', '--db', db, '-q', '--descriptions', descriptions,
    ...inputs.map((p) => path.join(data, p))]);
  return db;
};

// `serve --db db` on a free port; its URL. PUPPETSEARCH_WEB=DIR serves that page folder
// instead of the one built beside the program (to try a page without a build).
export const serve = async (db, extra = []) => {
  const web = process.env.PUPPETSEARCH_WEB ? ['--web', process.env.PUPPETSEARCH_WEB] : [];
  const { match } = await start(['serve', '--db', db, '--port', '0', ...web, ...extra], /http:\/\/\S+/);
  return match[0];
};

// Headless Chromium with a fresh profile; viewport and device scale as given.
export const launch = async ({ width = 1280, height = 800, scale = 1, profile = 'profile' } = {}) => {
  const context = await chromium.launchPersistentContext(path.join(out, profile), {
    executablePath: chromiumPath,
    headless: true,
    viewport: { width, height },
    deviceScaleFactor: scale,
    acceptDownloads: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
  contexts.push(context);
  return context;
};

// The page's helpers: page errors collected into `failures`, polling and screenshots.
export const attach = (page, failures) => {
  page.on('pageerror', (e) => failures.push(`page error: ${e.message}`));
  page.on('console', (m) => { if (m.type() === 'error') failures.push(`console: ${m.text()}`); });
  const waitFor = async (fn, argument, { timeout = 20000 } = {}) => {
    const end = Date.now() + timeout;
    for (;;) {
      if (await page.evaluate(fn, argument)) return;
      if (Date.now() > end) throw new Error(`timed out waiting for ${fn}`);
      await page.waitForTimeout(50);
    }
  };
  const shot = (name) => page.screenshot({ path: path.join(out, `${name}.png`) });
  return { waitFor, shot };
};

// Runs `body` and exits 1 with every failure (its own and the page's) on stderr.
export const main = async (body) => {
  const failures = [];
  try {
    await body(failures);
  } catch (e) {
    failures.push(e.stack || String(e));
  } finally {
    for (const c of contexts) await c.close().catch(() => {});
    stopAll();
  }
  if (failures.length) { console.error(failures.join('\n')); process.exit(1); }
  console.log(`ok: screenshots in ${out}`);
  process.exit(0);
};
