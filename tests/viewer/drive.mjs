// Drive a headless Chromium on a vic log served by `vic-run view` (tests/test_viewer.py).
//
//   node drive.mjs URL CHROMIUM PROFILE_DIR
//
// Loads URL, then answers commands on stdin, one per line:
//   shoot PATH   writes a screenshot to PATH and prints one JSON line: the panels (each
//                mosaic tile's box in CSS pixels and its text) and the requests it refused
//   quit         closes the browser
// Nothing leaves 127.0.0.1: every other request is aborted (and reported), and Chromium's
// own background services are off.
import { createInterface } from "node:readline";
import puppeteer from "puppeteer-core";

const [url, chromium, profile] = process.argv.slice(2);
const refused = [];
const browser = await puppeteer.launch({
  executablePath: chromium,
  headless: true,
  userDataDir: profile,
  args: [
    "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--disable-default-apps", "--no-first-run", "--disable-extensions",
    "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
    "--window-size=1600,1000",
  ],
});
try {
  const page = await browser.newPage();
  await page.setViewport({ width: 1600, height: 1000 });
  await page.setRequestInterception(true);
  page.on("request", (request) => {
    const target = request.url();
    if (/^(data|blob):/.test(target) || target.startsWith("http://127.0.0.1:")) {
      request.continue();
    } else {
      refused.push(target);
      request.abort();
    }
  });
  await page.goto(url, { waitUntil: "load", timeout: 60000 });
  console.log(JSON.stringify({ loaded: true }));
  for await (const line of createInterface({ input: process.stdin })) {
    const [command, path] = line.trim().split(/\s+/, 2);
    if (command === "quit") break;
    if (command !== "shoot") continue;
    await page.screenshot({ path });
    const panels = await page.evaluate(() =>
      [...document.querySelectorAll(".mosaic-tile")].map((tile) => {
        const box = tile.getBoundingClientRect();
        return { x: box.x, y: box.y, width: box.width, height: box.height,
                 text: tile.innerText.slice(0, 200) };
      }));
    console.log(JSON.stringify({ panels, refused }));
  }
} finally {
  await browser.close();
}
