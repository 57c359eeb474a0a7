import { createRequire } from 'module';
const require = createRequire(process.cwd() + '/');
const { chromium } = require('playwright-core');
const [out, waitS, step, ...xy] = process.argv.slice(2);
const url = 'http://127.0.0.1:9090/?url=rerun%2Bhttp://127.0.0.1:9876/proxy&renderer=webgl';
const browser = await chromium.launch({ executablePath: '/usr/bin/chromium',
  args: ['--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'] });
const page = await browser.newPage({ viewport: { width: 1600, height: 1000 } });
await page.goto(url);
await page.waitForTimeout(Number(waitS) * 1000);
if (step === 'end') { await page.keyboard.press('End'); } else { await page.keyboard.press('Home'); }
for (let k = 0; step !== "end" && k < Number(step); k++) { await page.keyboard.press("ArrowRight"); await page.waitForTimeout(150); }
await page.waitForTimeout(2000);
for (let i = 0; i + 1 < xy.length; i += 2) {
  await page.mouse.move(Number(xy[i])-20, Number(xy[i+1])-20); await page.waitForTimeout(300); await page.mouse.move(Number(xy[i]), Number(xy[i+1]), {steps: 10});
  await page.waitForTimeout(1500);
  await page.screenshot({ path: `${out}-${i/2}.png` });
}
await browser.close();
