import { resolve } from 'node:path';
import { defineConfig } from 'vite';

// One entry per page. Django serves frontend/dist under /static/, and the templates
// reference fixed names (assets/viewer.js, assets/viewer.css), so no content hashes.
const pages = ['viewer', 'spine', 'takes', 'jobs', 'job', 'job_new', 'annotate', 'survey', 'surveys', 'survey_analysis', 'dashboard', 'work'];

export default defineConfig({
  base: '/static/',
  publicDir: false,
  build: {
    outDir: resolve(import.meta.dirname, 'dist'),
    emptyOutDir: true,
    manifest: false,
    sourcemap: true,
    chunkSizeWarningLimit: 800,
    rollupOptions: {
      input: Object.fromEntries(pages.map((p) => [p, resolve(import.meta.dirname, `src/pages/${p}.js`)])),
      output: {
        entryFileNames: 'assets/[name].js',
        chunkFileNames: 'assets/[name].js',
        assetFileNames: 'assets/[name][extname]',
        // Stable, meaningful names for shared code: three.js (cached across pages) and ours.
        // Priorities matter: a group also captures its dependencies unless a higher one has them.
        codeSplitting: {
          groups: [
            { name: 'three', test: /[\\/]node_modules[\\/]three[\\/]/, priority: 30 },
            { name: 'vendor', test: /[\\/]node_modules[\\/]/, priority: 20 },
            { name: 'common', test: /[\\/]src[\\/](api|ui)[\\/].*\.js$/, priority: 10 },
          ],
        },
      },
    },
  },
  test: {
    include: ['test/**/*.test.js'],
    environment: 'node',
  },
});
