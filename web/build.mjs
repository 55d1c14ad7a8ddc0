// Bundles the viewer into web/dist: index.html, assets/viewer.js (three.js included,
// nothing loaded from the network at run time) and assets/viewer.css.
//   node build.mjs            production build (minified, with source map)
//   node build.mjs --dev      unminified
import { build } from 'esbuild';
import { copyFile, mkdir, rm } from 'node:fs/promises';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const dist = join(here, 'dist');
const dev = process.argv.includes('--dev');

await rm(dist, { recursive: true, force: true });
await mkdir(join(dist, 'assets'), { recursive: true });
const result = await build({
  entryPoints: { viewer: join(here, 'src/main.js'), 'viewer-style': join(here, 'src/style.css') },
  outdir: join(dist, 'assets'),
  bundle: true,
  format: 'esm',
  target: ['es2020', 'chrome90', 'firefox90', 'safari15'],
  minify: !dev,
  sourcemap: dev,
  legalComments: 'linked',
  metafile: true,
  logLevel: 'warning',
});
// esbuild names CSS entries after the entry; rename to the file index.html links.
await copyFile(join(dist, 'assets/viewer-style.css'), join(dist, 'assets/viewer.css'));
await rm(join(dist, 'assets/viewer-style.css'));
await rm(join(dist, 'assets/viewer-style.css.map'), { force: true });
await copyFile(join(here, 'index.html'), join(dist, 'index.html'));
const bytes = Object.values(result.metafile.outputs).reduce((n, o) => n + o.bytes, 0);
console.log(`web: built ${dist} (${(bytes / 1024).toFixed(0)} KiB)`);
