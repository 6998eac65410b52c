//! The two pictures in a real browser (Debian's Chromium, headless): the master's live map page
//! shows what `/status` reports and draws a map, and a replay of the tripod has every link and
//! every step and shows the robot moving. The HTTP endpoints want the master's token when it
//! has one.
//!
//! Ignored by plain `cargo test` (they need Chromium); `.ci/run` installs it and runs them with
//! `cargo test --workspace --release --test browser -- --ignored`.

use gaitmap_e2e::{
    binary, free_port, http_get, http_get_with, scratch, serve_map, succeeded, wait_for_port,
    Process,
};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// Debian's Chromium (or the one `CHROMIUM` names).
fn chromium() -> PathBuf {
    let path = std::env::var_os("CHROMIUM")
        .map_or_else(|| PathBuf::from("/usr/bin/chromium"), PathBuf::from);
    assert!(
        path.exists(),
        "{} is missing: install Debian's chromium package (`.ci/run` does)",
        path.display()
    );
    path
}

/// Runs headless Chromium on `url` with `what` (`--dump-dom` or `--screenshot=FILE`), after
/// giving the page's scripts `budget_ms` of virtual time; its own profile in `dir`.
fn browse(dir: &Path, url: &str, what: &str, budget_ms: u32) -> String {
    let profile = dir.join(format!("chromium-profile-{}", what.len() + url.len()));
    let out = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            // Containers often have a small /dev/shm; Chromium then crashes without this.
            "--disable-dev-shm-usage",
            "--hide-scrollbars",
            "--window-size=1280,860",
            &format!("--user-data-dir={}", profile.display()),
            &format!("--virtual-time-budget={budget_ms}"),
            what,
            url,
        ])
        .output()
        .expect("chromium runs");
    assert!(
        out.status.success(),
        "chromium failed on {url}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The pixels of a screenshot (RGBA or RGB bytes).
fn pixels(path: &Path) -> Vec<u8> {
    let decoder = png::Decoder::new(std::fs::File::open(path).expect("the screenshot exists"));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut buffer = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buffer).expect("a frame");
    buffer.truncate(info.buffer_size());
    buffer
}

/// How many different colours a screenshot holds (a blank page has one or two).
fn colours(pixels: &[u8]) -> usize {
    let mut seen: Vec<&[u8]> = pixels.chunks(4).collect();
    seen.sort_unstable();
    seen.dedup();
    seen.len()
}

/// The text of the element with `id` in a dumped DOM.
fn text_of<'a>(dom: &'a str, id: &str) -> &'a str {
    let start = dom
        .find(&format!("id=\"{id}\""))
        .unwrap_or_else(|| panic!("no element {id} in the page:\n{dom}"));
    let rest = &dom[start..];
    let open = rest.find('>').expect("a start tag") + 1;
    let close = rest[open..].find('<').expect("an end tag");
    &rest[open..open + close]
}

/// The numbers in a text, without thousands separators.
fn numbers(text: &str) -> Vec<u64> {
    text.replace(',', "")
        .split(|c: char| !c.is_ascii_digit())
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().expect("digits"))
        .collect()
}

/// A Rastrigin run on one thread with a budget no test outlasts, serving HTTP (with `env`, e.g.
/// a token); ready when returned, with its HTTP port.
fn endless_run(dir: &Path, niches: u32, env: &[(&str, &str)]) -> (Process, u16) {
    let http = free_port();
    let (out, cache) = (dir.join("run"), dir.join("cache"));
    let niches = niches.to_string();
    let master = Process::start_with_env(
        &binary("gaitmap-master"),
        &[
            "run",
            "--task",
            "rastrigin",
            "--niches",
            &niches,
            "--budget",
            "2000000000",
            "--batch-size",
            "100",
            "--dump-period",
            "2000000000",
            "--threads",
            "1",
            "--out",
            out.to_str().unwrap(),
            "--cvt-cache",
            cache.to_str().unwrap(),
            "--http",
            &format!("127.0.0.1:{http}"),
        ],
        &dir.join("master.log"),
        env,
    );
    wait_for_port(http, Duration::from_secs(120));
    (master, http)
}

/// A status field as a number.
fn status_number(port: u16, key: &str) -> u64 {
    let (code, body) = http_get(port, "/status").expect("/status answers");
    assert_eq!(code, 200, "{body}");
    let status: serde_json::Value = serde_json::from_str(&body).expect("JSON");
    status[key]
        .as_u64()
        .unwrap_or_else(|| panic!("{key} in {status}"))
}

#[test]
#[ignore = "needs Debian's chromium: .ci/run installs it and runs this with --ignored"]
fn the_live_map_page_shows_what_status_reports() {
    let dir = scratch("browser-map");
    // A run that outlasts the test, on one thread, so the numbers move while the page loads.
    let (_master, http) = endless_run(&dir, 300, &[]);
    let http_addr = format!("127.0.0.1:{http}");
    let url = format!("http://{http_addr}/");
    let before = (
        status_number(http, "evaluations"),
        status_number(http, "elites"),
    );
    let dom = browse(&dir, &url, "--dump-dom", 5000);
    let after = (
        status_number(http, "evaluations"),
        status_number(http, "elites"),
    );
    assert!(
        dom.contains("data-loaded=\"true\""),
        "the page's scripts did not finish:\n{dom}"
    );
    // The page shows a moment between the two /status answers around it.
    let shown = numbers(text_of(&dom, "run-evaluations"));
    assert_eq!(shown[1], 2_000_000_000, "evaluations planned: {shown:?}");
    assert!(
        before.0 <= shown[0] && shown[0] <= after.0,
        "{before:?} {shown:?} {after:?}"
    );
    let elites = numbers(text_of(&dom, "run-elites"));
    assert!(
        before.1 <= elites[0] && elites[0] <= after.1,
        "{before:?} {elites:?} {after:?}"
    );
    assert_eq!(elites[1], 300, "niches: {elites:?}");
    assert_eq!(text_of(&dom, "run-scheduling"), "generational");
    assert!(
        dom.contains("<td>local-0</td>"),
        "the worker is listed:\n{dom}"
    );
    let shot = dir.join("map.png");
    browse(
        &dir,
        &url,
        &format!("--screenshot={}", shot.display()),
        5000,
    );
    let colours = colours(&pixels(&shot));
    assert!(colours > 50, "the screenshot has only {colours} colours");
}

#[test]
#[ignore = "needs Debian's chromium: .ci/run installs it and runs this with --ignored"]
fn the_endpoints_want_the_token_and_the_page_asks_for_it() {
    let dir = scratch("browser-token");
    let token = "a-token-for-the-browser-test";
    let (_master, http) = endless_run(&dir, 100, &[("GAITMAP_TOKEN", token)]);
    let http_addr = format!("127.0.0.1:{http}");
    for path in [
        "/status",
        "/metrics",
        "/map.json",
        "/progress.json",
        "/elite/0",
        "/archive.dat",
    ] {
        assert_eq!(
            http_get(http, path).expect("an answer").0,
            401,
            "{path} without the token"
        );
    }
    let bearer = format!("Bearer {token}");
    // With the token: the status, and once the first generation is in, the archive.
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    loop {
        let (code, body) = http_get_with(http, "/status", &[("Authorization", &bearer)]).unwrap();
        assert_eq!(code, 200, "{body}");
        let status: serde_json::Value = serde_json::from_str(&body).expect("JSON");
        if status["elites"].as_u64() > Some(0) {
            break;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "no elite after a minute: {status}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let (code, archive) =
        http_get_with(http, "/archive.dat", &[("Authorization", &bearer)]).unwrap();
    assert_eq!(code, 200);
    assert!(archive.lines().count() > 0, "the archive has elites");
    // The page itself holds no data: it loads, and asks for the token.
    assert_eq!(http_get(http, "/").expect("an answer").0, 200);
    let dom = browse(&dir, &format!("http://{http_addr}/"), "--dump-dom", 3000);
    assert!(
        dom.contains("id=\"login\" style=\"display: block;\""),
        "the page does not ask for the token:\n{dom}"
    );
}

#[test]
#[ignore = "needs Debian's chromium: .ci/run installs it and runs this with --ignored"]
fn a_replay_of_the_tripod_has_every_link_and_step_and_moves() {
    let dir = scratch("browser-replay");
    let page = dir.join("walk.html");
    let out = Command::new(binary("gaitmap-adapt"))
        .args(["eval", "tripod", "--replay", page.to_str().unwrap()])
        .output()
        .expect("gaitmap-adapt runs");
    succeeded(&out);
    let size = std::fs::metadata(&page).expect("the replay exists").len();
    assert!(size < 4_000_000, "{size} bytes for 5 s");
    let url = format!("file://{}", page.display());
    let dom = browse(&dir, &format!("{url}#t=1"), "--dump-dom", 3000);
    assert!(
        dom.contains("data-links=\"19\" data-frames=\"1200\""),
        "{}",
        &dom[..dom.len().min(2000)]
    );
    assert_eq!(text_of(&dom, "link-count"), "19");
    assert_eq!(text_of(&dom, "frame-count"), "1200");
    let (early, late) = (dir.join("early.png"), dir.join("late.png"));
    browse(
        &dir,
        &format!("{url}#t=0.5"),
        &format!("--screenshot={}", early.display()),
        3000,
    );
    browse(
        &dir,
        &format!("{url}#t=3"),
        &format!("--screenshot={}", late.display()),
        3000,
    );
    let (a, b) = (pixels(&early), pixels(&late));
    assert!(
        colours(&a) > 50 && colours(&b) > 50,
        "a screenshot is blank"
    );
    let differing = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    assert!(
        differing > a.len() / 100,
        "the robot did not move: {differing} bytes differ"
    );
}

/// Serves `map` (with `centroids`) with the page; the server and its HTTP port.
fn served(dir: &Path, name: &str, map: &Path, centroids: &Path) -> (Process, u16) {
    let (server, _, http) = serve_map(map, centroids, true, &dir.join(format!("{name}.log")));
    (server, http.expect("the page was asked for"))
}

#[test]
#[ignore = "needs Debian's chromium: .ci/run installs it and runs this with --ignored"]
fn a_served_map_shows_its_units_its_curves_and_no_run_rows() {
    let dir = scratch("browser-served");
    let run = dir.join("map");
    let built = Command::new(binary("gaitmap-master"))
        .args([
            "run",
            "--niches",
            "100",
            "--budget",
            "3000",
            "--duration",
            "1",
            "--no-http",
        ])
        .args(["--out", run.to_str().unwrap()])
        .args(["--cvt-cache", dir.join("cache").to_str().unwrap()])
        .output()
        .unwrap();
    succeeded(&built);
    let (map, centroids) = (
        run.join("archive_3000.dat"),
        run.join("centroids_100_6.dat"),
    );

    // In its run directory: the walk length from config.toml (1 s), the curves from log.dat.
    let (_server, http) = served(&dir, "in-run-dir", &map, &centroids);
    let dom = browse(
        &dir,
        &format!("http://127.0.0.1:{http}/"),
        "--dump-dom",
        3000,
    );
    assert!(dom.contains("data-loaded=\"true\""), "{dom}");
    assert!(text_of(&dom, "run-best").ends_with(" m/s"), "{dom}");
    assert!(text_of(&dom, "run-mean").ends_with(" m/s"), "{dom}");
    assert!(text_of(&dom, "run-qd-score").ends_with(" m"), "{dom}");
    assert!(
        text_of(&dom, "run-map-file").ends_with("archive_3000.dat"),
        "{dom}"
    );
    assert_eq!(
        numbers(text_of(&dom, "run-evaluations"))[0],
        3000,
        "from its log.dat"
    );
    for run_only in [
        "run-last-checkpoint",
        "run-scheduling",
        "run-eta",
        "run-rejected-results",
    ] {
        assert!(
            !dom.contains(&format!("id=\"{run_only}\"")),
            "{run_only} shown:\n{dom}"
        );
    }
    assert!(
        dom.contains("<section id=\"progress\">"),
        "the curves are shown:\n{dom}"
    );
    let (_, status) = http_get(http, "/status").unwrap();
    let status: serde_json::Value = serde_json::from_str(&status).unwrap();
    assert_eq!(status["duration_s"], 1.0, "{status}");

    // Alone: 5 s, the reference format's unit for hexapod genomes, and no empty curves.
    let alone = dir.join("alone");
    std::fs::create_dir_all(&alone).unwrap();
    std::fs::copy(&map, alone.join("archive_8000.dat")).unwrap();
    let (_alone_server, http) = served(&dir, "alone", &alone.join("archive_8000.dat"), &centroids);
    let dom = browse(
        &dir,
        &format!("http://127.0.0.1:{http}/"),
        "--dump-dom",
        3000,
    );
    assert!(text_of(&dom, "run-best").ends_with(" m/s"), "{dom}");
    assert!(
        dom.contains("id=\"progress\" style=\"display: none;\""),
        "{dom}"
    );
    assert!(!dom.contains("id=\"run-evaluations\""), "{dom}");
}
