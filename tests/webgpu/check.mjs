// Hands every kernel in DIR (JSON files {name, wgsl, entry, constants}, as
// tests/suite/portability.rs writes them) to headless Chromium's WebGPU:
// createShaderModule, getCompilationInfo, then createComputePipelineAsync
// with the kernel's override constants, on a device with WebGPU's default
// limits. Prints one line per kernel and a summary; exits 1 on any error or
// warning message, 2 when WebGPU is unavailable.
//   node check.mjs DIR [CHROMIUM]
import puppeteer from 'puppeteer-core';
import { readdirSync, readFileSync } from 'node:fs';
import { join, dirname } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const dir = process.argv[2];
const chromium = process.argv[3] || '/usr/bin/chromium';
if (!dir) {
  console.error('usage: node check.mjs DIR [CHROMIUM]');
  process.exit(2);
}
const kernels = readdirSync(dir).filter((f) => f.endsWith('.json')).sort().map((f) => JSON.parse(readFileSync(join(dir, f), 'utf8')));
const browser = await puppeteer.launch({
  executablePath: chromium,
  headless: true,
  args: ['--no-sandbox', '--enable-unsafe-webgpu', '--disable-background-networking', '--disable-component-update',
    '--disable-sync', '--no-first-run', '--disable-quic'],
});
let failed = 0;
try {
  const page = await browser.newPage();
  await page.goto(pathToFileURL(join(dirname(fileURLToPath(import.meta.url)), 'page.html')).href);
  const adapter = await page.evaluate(async () => {
    if (!navigator.gpu) return null;
    const a = await navigator.gpu.requestAdapter();
    return a ? `${a.info.vendor} ${a.info.architecture}`.trim() : null;
  });
  if (!adapter) {
    console.error('no WebGPU adapter in headless Chromium');
    process.exit(2);
  }
  console.log(`WebGPU adapter: ${adapter}, ${kernels.length} kernels`);
  for (const k of kernels) {
    const r = await page.evaluate(async (k) => {
      const a = await navigator.gpu.requestAdapter();
      const d = await a.requestDevice();
      const errors = [];
      d.pushErrorScope('validation');
      const m = d.createShaderModule({ code: k.wgsl });
      const info = await m.getCompilationInfo();
      for (const msg of info.messages) errors.push(`${msg.type} ${msg.lineNum}:${msg.linePos}: ${msg.message}`);
      if (!errors.length) {
        try {
          await d.createComputePipelineAsync({ layout: 'auto', compute: { module: m, entryPoint: k.entry, constants: k.constants } });
        } catch (e) {
          errors.push(`pipeline: ${e.message}`);
        }
      }
      const e = await d.popErrorScope();
      if (e) errors.push(`validation: ${e.message}`);
      d.destroy();
      return errors;
    }, k);
    if (r.length) {
      failed++;
      console.log(`FAIL ${k.name}`);
      for (const line of r) console.log(`  ${line}`);
    } else {
      console.log(`ok   ${k.name}`);
    }
  }
} finally {
  await browser.close();
}
console.log(`${kernels.length - failed} of ${kernels.length} kernels accepted`);
process.exit(failed ? 1 : 0);
