// Loads the cavemap viewer page in Debian's Chromium (headless, driven by playwright-core), waits
// until the map has cells, the slice panel a slice, the ROV marker has moved and the status line
// a status, takes a
// screenshot, and prints one JSON line: the page's own figures (window.cavemapViewer.stats()),
// how many distinct colours the 3-D canvas shows and what share of it is not background, and the
// status line. Exit code 1 (with "error" in the JSON) if the page did not get there in time.
//
//   node viewer_page.mjs URL SCREENSHOT.png [TIMEOUT_MS] [--no-rov] [--hold SECONDS]
//
// --no-rov: a map file (`cavemap view`) has no ROV; wait for the map alone.
// --hold S: then stay S seconds and report what the page received meanwhile ("hold": bytes,
// map frames, per second): the update traffic of a page that watches.
import { chromium } from "playwright-core";
import { existsSync } from "node:fs";

const [url, screenshot, timeoutArg] = process.argv.slice(2);
const needRov = !process.argv.includes("--no-rov");
const holdAt = process.argv.indexOf("--hold");
const holdSeconds = holdAt > 0 ? Number(process.argv[holdAt + 1]) : 0;
const timeout = Number(timeoutArg || 30000);
const executablePath = "/usr/bin/chromium";
if (!url || !screenshot) {
  console.error("usage: node viewer_page.mjs URL SCREENSHOT.png [TIMEOUT_MS] [--no-rov]");
  process.exit(2);
}
if (!existsSync(executablePath)) {
  console.log(JSON.stringify({ error: `${executablePath} is missing: install Debian's chromium (./setup.sh deps)` }));
  process.exit(1);
}

// The flags this machine needs (docs/testing.md): no sandbox as root, software GL, and no
// background traffic to hosts a closed network refuses. Playwright gives it a fresh profile.
const browser = await chromium.launch({
  executablePath,
  headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
const result = { url };
let code = 0;
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 850 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(e.message));
  const t0 = Date.now();
  await page.goto(url);
  try {
    await page.waitForFunction((rov) => {
      const v = window.cavemapViewer;
      if (!v) return false;
      const s = v.stats();
      return s.cells > 0 && s.mapComplete && s.slice !== null && (!rov || s.rovMoved) &&
        s.statusLine.includes("map v");
    }, needRov, { timeout, polling: 200 });
  } catch (e) {
    result.error = "the page did not show the map, a slice" + (needRov ? " and a moving ROV" : "") + ` within ${timeout} ms`;
    code = 1;
  }
  // Two more frames so that the screenshot shows what the figures say.
  await page.waitForTimeout(1500);
  if (holdSeconds > 0 && code === 0) {
    const a = await page.evaluate(() => window.cavemapViewer.stats());
    await page.waitForTimeout(holdSeconds * 1000);
    const b = await page.evaluate(() => window.cavemapViewer.stats());
    result.hold = { seconds: holdSeconds, bytes: b.bytes - a.bytes, frames: b.frames - a.frames,
      bytes_per_s: (b.bytes - a.bytes) / holdSeconds, cells_before: a.cells, cells_after: b.cells,
      version_before: a.version, version_after: b.version };
  }
  result.wait_ms = Date.now() - t0;
  result.stats = await page.evaluate(() => window.cavemapViewer ? window.cavemapViewer.stats() : null);
  result.canvas = await page.evaluate(() => {
    const c = document.querySelector("#view canvas");
    const w = Math.min(c.width, 1200), h = Math.min(c.height, 800);
    const copy = document.createElement("canvas");
    copy.width = w; copy.height = h;
    const ctx = copy.getContext("2d");
    ctx.drawImage(c, 0, 0, w, h, 0, 0, w, h);
    const d = ctx.getImageData(0, 0, w, h).data;
    const colours = new Set();
    let foreground = 0;
    for (let i = 0; i < d.length; i += 4) {
      colours.add((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]);
      // The background is #0d1117.
      if (Math.abs(d[i] - 13) + Math.abs(d[i + 1] - 17) + Math.abs(d[i + 2] - 23) > 24) foreground++;
    }
    return { width: w, height: h, distinct_colours: colours.size, foreground_share: foreground / (w * h) };
  });
  result.device_rows = await page.evaluate(() =>
    Array.from(document.querySelectorAll("#devices tbody tr")).map((tr) =>
      Array.from(tr.children).slice(0, 2).map((td) => td.textContent)));
  result.page_errors = errors;
  await page.screenshot({ path: screenshot });
  result.screenshot = screenshot;
} catch (e) {
  result.error = String(e && e.message ? e.message : e);
  code = 1;
} finally {
  await browser.close();
}
console.log(JSON.stringify(result));
process.exit(code);
