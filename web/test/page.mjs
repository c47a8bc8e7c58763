// End-to-end check of the studio's page in headless Debian chromium (playwright-core): load it,
// wait for the first deployed state, move the Möbius slider (its text box, as a user typing a
// value), wait for the re-deployed state, read the energy the page shows, save screenshots and
// the edited design; then run an analysis job (self-weight, 4 modes) from the jobs folder, wait for
// its result in the view and pick its first mode; export model.3dm (rhino3dm's WebAssembly from the
// web folder); then choose a surface (SURFACE, a cshell.surface/1 file) and run the inverse design
// job on a 6 x 6 grid (40 flattening and 4 optimization iterations), waiting for its result coloured
// by deviation. Usage: node page.mjs URL OUTDIR SURFACE [CHROMIUM]; prints one JSON line.
import { chromium } from 'playwright-core';
import { writeFileSync } from 'node:fs';

const [url, out, surface, exe = '/usr/bin/chromium'] = process.argv.slice(2);
let browser;
try {
  browser = await chromium.launch({ executablePath: exe, headless: true,
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'] });
} catch (e) {
  console.log(JSON.stringify({ skipped: `chromium cannot start: ${String(e.message).split('\n')[0]}` }));
  process.exit(0);
}
const page = await browser.newPage({ viewport: { width: 1100, height: 620 } });
const errors = [];
page.on('pageerror', (e) => errors.push(String(e)));
await page.goto(url);
await page.waitForFunction(() => window.studio && window.studio.ready && window.studio.deploys >= 1, null, { timeout: 60000 });
const first = await page.evaluate(() => document.getElementById('energy').dataset.energy);
await page.screenshot({ path: `${out}/studio_start.png` });
const before = await page.evaluate(() => window.studio.deploys);
const box = page.locator('.lil-gui .controller', { hasText: 'Möbius tilt rx' }).locator('input');
await box.fill('25');
await box.press('Enter');
await page.waitForFunction((n) => window.studio.deploys > n && window.studio.session.edits.length === 1, before,
  { timeout: 60000 });
const shown = await page.evaluate(() => ({
  energy: Number(document.getElementById('energy').dataset.energy),
  text: document.getElementById('energy').textContent,
  angle: window.studio.state.angle_deg,
  edits: window.studio.session.edits,
  message: document.getElementById('msg').textContent,
}));
await page.screenshot({ path: `${out}/studio_mobius.png` });
const design = await page.evaluate(async () => (await fetch('/api/export/design.json')).text());
writeFileSync(`${out}/design.json`, design);
await page.locator('.lil-gui .controller', { hasText: 'analyze' }).filter({ hasNotText: 'choose' }).locator('button').click();
await page.waitForFunction(() => window.studio.result && window.studio.result.kind === 'analyze', null, { timeout: 120000 });
const mode = page.locator('.lil-gui .controller', { hasText: 'mode' }).filter({ hasNotText: 'modes' }).locator('select');
await mode.selectOption({ index: 1 });
await page.waitForTimeout(300);
await page.screenshot({ path: `${out}/studio_analysis.png` });
const analysis = await page.evaluate(() => ({
  kind: window.studio.result.kind, modes: window.studio.result.modes.length,
  max_displacement: window.studio.result.max_displacement, job: document.getElementById('job').textContent,
  colour: document.getElementById('cblabel').textContent,
}));
await page.locator('.lil-gui .controller', { hasText: 'model.3dm' }).locator('button').click();
await page.waitForFunction(() => window.studio.exported3dm > 0, null, { timeout: 60000 });
const exported3dm = await page.evaluate(() => window.studio.exported3dm);
const chooser = page.waitForEvent('filechooser');
await page.locator('.lil-gui .controller', { hasText: 'choose target' }).locator('button').click();
await (await chooser).setFiles(surface);
for (const [name, value] of [['flatten rows', '6'], ['flatten cols', '6'], ['max iterations', '4']]) {
  const input = page.locator('.lil-gui .controller', { hasText: name }).locator('input');
  await input.fill(value);
  await input.press('Enter');
}
await page.locator('.lil-gui .controller', { hasText: 'inverse design' }).locator('button').click();
await page.waitForFunction(() => window.studio.result && window.studio.result.kind === 'inverse', null, { timeout: 180000 });
await page.waitForTimeout(300);
await page.screenshot({ path: `${out}/studio_inverse.png` });
const inverse = await page.evaluate(() => ({
  kind: window.studio.result.kind, iterations: window.studio.result.iterations,
  flatten_iterations: window.studio.result.flatten.iterations, joints: window.studio.session.joints,
  max_deviation: window.studio.result.max_deviation, job: document.getElementById('job').textContent,
  colour: document.getElementById('cblabel').textContent,
}));
await browser.close();
console.log(JSON.stringify({ first: Number(first), ...shown, analysis, exported3dm, inverse, errors }));
