// Vite build of the viewer bundle into the Python package, so an installed palooza
// serves it without Node.js.
import { defineConfig } from "vite";

export default defineConfig({
  base: "./",
  build: {
    outDir: "../src/palooza/apps/viewer/static",
    emptyOutDir: true,
    chunkSizeWarningLimit: 1024,
  },
});
