// Bundle the studio's page into one folder (argument: the output folder, e.g. build/studio-web):
// app.js (three.js, lil-gui, uPlot, rhino3dm and src/ bundled by esbuild), app.css, index.html
// and rhino3dm.wasm (OpenNURBS, loaded by the .3dm export). Nothing is fetched from the network at
// run time, so the built page works offline.
import { build } from 'esbuild';
import { copyFileSync, mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const out = process.argv[2];
if (!out) {
  console.error('usage: node build.mjs OUTDIR');
  process.exit(2);
}
mkdirSync(out, { recursive: true });
await build({
  entryPoints: [join(here, 'src/main.js')],
  bundle: true,
  minify: true,
  format: 'esm',
  target: 'es2020',
  outfile: join(out, 'app.js'),
  external: ['node:module'], // rhino3dm's Node branch, never taken in a browser
  logLevel: 'warning',
});
copyFileSync(join(here, 'node_modules/rhino3dm/rhino3dm.wasm'), join(out, 'rhino3dm.wasm'));
const css = readFileSync(join(here, 'node_modules/uplot/dist/uPlot.min.css'), 'utf8') +
  readFileSync(join(here, 'src/studio.css'), 'utf8');
writeFileSync(join(out, 'app.css'), css);
copyFileSync(join(here, 'src/index.html'), join(out, 'index.html'));
console.log(`studio page built in ${out}`);
