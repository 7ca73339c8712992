// Vite build of the dashboard: `npm run build` writes web/dist, which the rtlplan server embeds.
// `npm run dev` proxies the API and the WebSocket to a server on RTLPLAN_URL (default :8080).
import { defineConfig } from 'vite';

const target = process.env.RTLPLAN_URL ?? 'http://127.0.0.1:8080';

export default defineConfig({
  base: '/',
  build: {
    outDir: 'dist',
    target: 'es2022',
    chunkSizeWarningLimit: 1500,
    sourcemap: false,
  },
  worker: { format: 'es' },
  server: {
    proxy: {
      '/api': { target },
      '/ws': { target: target.replace(/^http/, 'ws'), ws: true },
    },
  },
});
