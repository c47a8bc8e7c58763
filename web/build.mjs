// Bundle the studio's page into one folder (argument: the output folder, e.g. build/studio-web):
// app.js (three.js, lil-gui, uPlot and src/ bundled by esbuild), app.css, index.html. Nothing is
// fetched at run time, so the built page works offline.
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
  logLevel: 'warning',
});
const css = readFileSync(join(here, 'node_modules/uplot/dist/uPlot.min.css'), 'utf8') +
  readFileSync(join(here, 'src/studio.css'), 'utf8');
writeFileSync(join(out, 'app.css'), css);
copyFileSync(join(here, 'src/index.html'), join(out, 'index.html'));
console.log(`studio page built in ${out}`);
