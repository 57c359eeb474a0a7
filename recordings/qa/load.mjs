// Load test of a recording in the real Rerun web viewer (WebGL), headless:
// prints every 5 s the total RSS of Chromium's processes, and takes a
// screenshot every 30 s (OUT-<s>s.png).
//
//   rerun FILE.rrd --serve-web --bind 127.0.0.1 --port 9876 --web-viewer-port 9090 &
//   node recordings/qa/load.mjs OUT [SECONDS]
//
// Needs Debian's `chromium` and `npm install playwright-core`, run from the
// folder that holds its node_modules.
import { createRequire } from 'module';
import { execSync } from 'child_process';
const require = createRequire(process.cwd() + '/');
const { chromium } = require('playwright-core');
const [out = 'load', total = '90'] = process.argv.slice(2);
const url = 'http://127.0.0.1:9090/?url=rerun%2Bhttp://127.0.0.1:9876/proxy&renderer=webgl';
const t0 = Date.now();
const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist',
         '--no-sandbox', '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});
const page = await browser.newPage({ viewport: { width: 1600, height: 1000 } });
await page.goto(url);
const rss = () => {
  try {
    const kb = execSync("ps -C chromium -o rss= | awk '{s+=$1} END {print s}'").toString().trim();
    return Math.round(Number(kb) / 1024);
  } catch { return -1; }
};
for (let s = 5; s <= Number(total); s += 5) {
  await page.waitForTimeout(5000);
  const heap = await page.evaluate(() => (performance.memory ? Math.round(performance.memory.usedJSHeapSize / 1048576) : -1)).catch(() => -1);
  console.log(`t=${((Date.now() - t0) / 1000).toFixed(0)}s chromium_rss_mb=${rss()} js_heap_mb=${heap}`);
  if (s % 30 === 0) await page.screenshot({ path: `${out}-${s}s.png` });
}
await browser.close();
