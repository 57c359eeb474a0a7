// Screenshots of a recording in the real Rerun web viewer (WebGL), headless.
//
//   rerun FILE.rrd --serve-web --bind 127.0.0.1 --port 9876 --web-viewer-port 9090 &
//   node recordings/qa/screenshot.mjs OUT_PREFIX [WAIT_SECONDS] [SEEK_FRACTIONS...]
//
// Needs Debian's `chromium` and `npm install playwright-core`, run from the
// folder that holds its node_modules. Writes OUT_PREFIX-<fraction>.png for each fraction of
// the time line (0 = the first iteration, 1 = the end), seeking with the
// time panel's keyboard shortcuts (Home / End / arrow keys); `iN` steps N
// times from the start.
import { createRequire } from 'module';
// playwright-core from the current directory's node_modules (or NODE_PATH).
const require = createRequire(process.cwd() + '/');
const { chromium } = require('playwright-core');

const [out = 'shot', waitS = '25', ...fractions] = process.argv.slice(2);
const url =
  process.env.RERUN_WEB_URL ??
  'http://127.0.0.1:9090/?url=rerun%2Bhttp://127.0.0.1:9876/proxy&renderer=webgl';
const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
const page = await browser.newPage({ viewport: { width: 1600, height: 1000 } });
page.on('console', (m) => {
  if (m.type() === 'error') console.error('viewer:', m.text().slice(0, 200));
});
await page.goto(url);
await page.waitForTimeout(Number(waitS) * 1000);
const fs = fractions.length ? fractions : ['end'];
for (const f of fs) {
  if (f === 'start') {
    await page.keyboard.press('Home');
  } else if (f === 'end') {
    await page.keyboard.press('End');
  } else if (/^i\d+$/.test(f)) {
    // iN: N steps of the time cursor from the first iteration.
    await page.keyboard.press('Home');
    // One step per frame: presses faster than the viewer's frames get lost.
    for (let k = 0; k < Number(f.slice(1)); k++) {
      await page.keyboard.press('ArrowRight');
      await page.waitForTimeout(120);
    }
  }
  await page.waitForTimeout(3000);
  await page.screenshot({ path: `${out}-${f}.png` });
  console.log(`${out}-${f}.png`);
}
await browser.close();
