//! `sortie plot --animate` in a real browser (issue 37, part 2): headless Chromium loads the
//! page at two times given as `#t=SECONDS` and the rendered DOM is read back: the tick shown,
//! a crashed UAV drawn as crashed (and not before its crash), and a planner's layers (MPC's
//! believed obstacles) drawn at that time. CI installs Debian's `chromium` and sets
//! `SORTIE_REQUIRE_CHROMIUM=1`; elsewhere a machine without it says so and checks nothing more.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn chromium() -> Option<PathBuf> {
    let paths = std::env::var_os("PATH")?;
    std::env::split_paths(&paths)
        .flat_map(|p| ["chromium", "chromium-browser"].map(|name| p.join(name)))
        .find(|p| p.exists())
}

/// The DOM after the page's scripts ran, as headless Chromium dumps it.
fn rendered(browser: &Path, page: &Path, at_seconds: f64, profile: &Path) -> String {
    let url = format!("file://{}#t={at_seconds}", page.display());
    let out = Command::new(browser)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run"])
        .args(["--disable-background-networking", "--disable-component-update", "--disable-sync"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(["--virtual-time-budget=2000", "--dump-dom", &url])
        .output()
        .expect("chromium runs");
    assert!(out.status.success(), "chromium failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn animate(replay: &str, dir: &Path) -> PathBuf {
    let html = dir.join(format!("{replay}.html"));
    let o = Command::new(env!("CARGO_BIN_EXE_sortie"))
        .args(["plot", root().join("replays").join(format!("{replay}.mcap")).to_str().unwrap(), "--animate", "--out"])
        .arg(&html)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    html
}

/// The `visibility` the crash marker of UAV `id` has in a dumped DOM.
fn crash_marker(dom: &str, id: u32) -> String {
    let at = dom.find(&format!("class=\"crashed\" data-uav=\"{id}\"")).expect("a crash marker per UAV");
    let tag = &dom[at..at + dom[at..].find('>').unwrap()];
    tag.split("visibility=\"").nth(1).and_then(|v| v.split('"').next()).unwrap_or("").to_owned()
}

#[test]
fn the_animation_shows_each_layer_at_the_time_in_its_url_in_a_real_browser() {
    let Some(browser) = chromium() else {
        assert!(
            std::env::var("SORTIE_REQUIRE_CHROMIUM").as_deref() != Ok("1"),
            "SORTIE_REQUIRE_CHROMIUM=1 but chromium is not installed (apt-get install chromium)"
        );
        eprintln!("chromium not found (apt-get install chromium): the browser test was not run");
        return;
    };
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-browser-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();

    // crash_wall: UAV 1 flies into a wall at 6.3 s.
    let page = animate("crash_wall", &dir);
    let before = rendered(&browser, &page, 2.0, &dir.join("profile-a"));
    assert!(
        before.contains("(t = 2.0 s)"),
        "opened at 2 s: {}",
        &before[before.find("id=\"label\"").unwrap_or(0)..][..80]
    );
    assert_eq!(crash_marker(&before, 1), "hidden", "not crashed yet at 2 s");
    let after = rendered(&browser, &page, 6.3, &dir.join("profile-b"));
    assert!(after.contains("(t = 6.3 s)"));
    assert_eq!(crash_marker(&after, 1), "visible", "shown as crashed after its crash");

    // An MPC flight: its believed obstacles are a layer of the page, drawn at that time.
    let page = animate("paper000_mpc_cross", &dir);
    let dom = rendered(&browser, &page, 10.0, &dir.join("profile-c"));
    let layer = dom.split("data-topic=\"/beliefs\">").nth(1).expect("a /beliefs layer");
    let layer = &layer[..layer.find("</g>").unwrap()];
    assert!(layer.matches("<polyline").count() >= 4, "believed circles drawn at 10 s:\n{layer:.400}");
    let plans = dom.split("data-topic=\"/plans\">").nth(1).expect("a /plans layer");
    assert!(plans[..plans.find("</g>").unwrap()].contains("<polyline"), "plans drawn at 10 s");
}
