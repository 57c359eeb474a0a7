// A screenshot of the live web viewer a running session streams to (no seeking:
// the time panel follows the newest iteration).
//
//   rerun --serve-web --bind 127.0.0.1 --port 9876 --web-viewer-port 9090 &
//   node recordings/qa/live.mjs OUT.png [WAIT_SECONDS]
//
// Needs Debian's `chromium` and `npm install playwright-core` (run from the
// folder that holds its node_modules).
import { createRequire } from 'module';
const require = createRequire(process.cwd() + '/');
const { chromium } = require('playwright-core');
const [out, waitS = '25'] = process.argv.slice(2);
const url = 'http://127.0.0.1:9090/?url=rerun%2Bhttp://127.0.0.1:9876/proxy&renderer=webgl';
const browser = await chromium.launch({ executablePath: '/usr/bin/chromium',
  args: ['--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist', '--no-sandbox', '--disable-background-networking', '--disable-component-update', '--disable-sync'] });
const page = await browser.newPage({ viewport: { width: 1600, height: 1000 } });
await page.goto(url);
await page.waitForTimeout(Number(waitS) * 1000);
await page.screenshot({ path: out });
console.log(out);
await browser.close();
