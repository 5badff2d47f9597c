//! Every kind of figure sortie draws is rendered to PNG by an independent SVG renderer
//! (resvg), so a malformed SVG fails a test; the PNGs are kept under `target/figures/` to be
//! looked at. Kinds: a report's box plot per metric, its convergence curves, a world plot.

use std::path::{Path, PathBuf};
use std::process::Command;

use resvg::{tiny_skia, usvg};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn sortie(args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_sortie")).args(args).output().unwrap();
    assert!(o.status.success(), "sortie {args:?}: {}", String::from_utf8_lossy(&o.stderr));
}

/// Renders `svg` to `png`; returns the share of pixels that are not white.
fn render(svg: &Path, png: &Path) -> f64 {
    let text = std::fs::read_to_string(svg).unwrap();
    let tree = usvg::Tree::from_str(&text, &usvg::Options::default())
        .unwrap_or_else(|e| panic!("{} is not valid SVG: {e}", svg.display()));
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height()).expect("a figure has a size");
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    pixmap.save_png(png).unwrap();
    let px = pixmap.pixels();
    px.iter().filter(|p| (p.red(), p.green(), p.blue()) != (255, 255, 255)).count() as f64 / px.len() as f64
}

#[test]
fn every_figure_kind_renders_to_png() {
    let work = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-figures-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).unwrap();
    std::fs::copy(root().join("scenarios/paper000/table3.ron"), work.join("table3.ron")).unwrap();
    std::fs::write(
        work.join("exp.ron"),
        r#"(name: "figs", scenarios: ["table3.ron"], seeds: List([1, 2, 3, 4]),
            variants: [(path: "uavs[*].planner.PsoDubins.method", name: Some("method"), values: ["DubinsPso", "BSpline"])],
            metrics: ["pm.final_length", "arrival_time_s"],
            reference: [(scenario: "paper000_table3", variant: "method=DubinsPso", metric: "pm.final_length", value: 1290)])"#,
    )
    .unwrap();
    let (exp, out, plots) = (work.join("exp.ron"), work.join("out"), work.join("plots"));
    sortie(&["batch", exp.to_str().unwrap(), "--out", out.to_str().unwrap(), "--record"]);
    sortie(&["report", out.to_str().unwrap(), format!("--plots={}", plots.display()).as_str()]);
    let replay = out.join("replays/paper000_table3__method_DubinsPso__seed1.mcap");
    let world = plots.join("world.svg");
    sortie(&["plot", replay.to_str().unwrap(), "--out", world.to_str().unwrap()]);

    let keep = root().join("target/figures");
    std::fs::create_dir_all(&keep).unwrap();
    let mut kinds = 0;
    for name in ["pm_final_length.svg", "arrival_time_s.svg", "curve_pso_best_length.svg", "world.svg"] {
        let svg = plots.join(name);
        assert!(svg.exists(), "{name} was not drawn");
        let inked = render(&svg, &keep.join(name.replace(".svg", ".png")));
        assert!(inked > 0.005, "{name}: only {inked:.4} of the picture is drawn");
        kinds += 1;
    }
    assert_eq!(kinds, 4);
}

/// `sortie plot --animate` writes one self-contained page: the world plot, a slider over
/// every recorded tick, and each UAV's poses from the replay; nothing is fetched from anywhere.
#[test]
fn an_animated_replay_is_one_self_contained_html_page() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-animate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (replay, html) = (root().join("replays/paper004_v_formation.mcap"), dir.join("v.html"));
    sortie(&["plot", replay.to_str().unwrap(), "--animate", "--out", html.to_str().unwrap()]);
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.starts_with("<!DOCTYPE html>") && page.contains("<svg") && page.contains("type=\"range\""));
    assert!(!page.contains("src=\"http") && !page.contains("href=\"http"), "no remote resources");
    assert!(!page.contains("<script src"), "scripts are inline");
    let data_start = page.find("const data = ").unwrap() + "const data = ".len();
    let data_end = data_start + page[data_start..].find(";\n").unwrap();
    let data: serde_json::Value = serde_json::from_str(&page[data_start..data_end]).unwrap();
    let ticks = data["ticks"].as_array().unwrap().len();
    assert!(ticks > 100, "every recorded tick: {ticks}");
    assert_eq!(data["uavs"].as_array().unwrap().len(), 3);
    assert!(data["uavs"].as_array().unwrap().iter().all(|u| u["pts"].as_array().unwrap().len() == ticks));
}

/// A world plot of a large fleet (72 UAVs: a legend of many rows) holds every label: the
/// picture grows to the legend instead of cutting its last rows off.
#[test]
fn a_large_fleets_legend_fits_inside_the_picture() {
    let dir = root().join("target/figures");
    std::fs::create_dir_all(&dir).unwrap();
    let svg = dir.join("fleet_grid.svg");
    sortie(&["plot", &root().join("replays/fleet_grid.mcap").to_string_lossy(), "--out", &svg.to_string_lossy()]);
    let text = std::fs::read_to_string(&svg).unwrap();
    let number = |s: &str, key: &str| -> f64 {
        let at = s.find(key).expect("attribute") + key.len();
        s[at..].split('"').next().unwrap().parse().unwrap()
    };
    let height = number(&text, "height=\"");
    let labels: Vec<&str> = text.split("<text ").skip(1).collect();
    assert!(labels.iter().any(|t| t.contains(">UAV 71<")), "the last UAV has a legend entry");
    assert!(labels.iter().any(|t| t.contains("crash<")), "the crash mark has a legend entry");
    for t in labels {
        let y = number(t, "y=\"");
        assert!(y < height, "a label at y = {y} lies below the picture's {height}");
    }
    assert!(render(&svg, &dir.join("fleet_grid.png")) > 0.005);
}

/// Past 100 UAVs the legend gives the fleet one entry, not one a UAV: a 1 000-UAV plot's
/// legend would otherwise be 1 000 entries, taller than the world drawn above it.
#[test]
fn a_fleet_of_hundreds_gets_one_legend_entry() {
    let dir = root().join("target/figures");
    std::fs::create_dir_all(&dir).unwrap();
    let uavs: String = (0..150)
        .map(|i| {
            let y = 20 + 12 * i;
            format!("(id: {i}, start: (x: 20, y: {y}), goal: (x: 480, y: {y}), initial_speed: 40, planner: Direct(cruise_speed: 40)),\n")
        })
        .collect();
    let scenario = dir.join("fleet_of_150.ron");
    let text = format!(
        "(name: \"fleet_of_150\", dt: 0.1, end: (max_ticks: 20), world: (min: (0, 0), max: (500, 1840)), uavs: [\n{uavs}])\n"
    );
    std::fs::write(&scenario, text).unwrap();
    let (replay, svg) = (dir.join("fleet_of_150.mcap"), dir.join("fleet_of_150.svg"));
    sortie(&["run", "-q", &scenario.to_string_lossy(), "--out", &replay.to_string_lossy()]);
    sortie(&["plot", &replay.to_string_lossy(), "--out", &svg.to_string_lossy()]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains(">150 UAVs, ids 0–149 (colours repeat every 7)<"), "one entry for the fleet");
    assert!(!text.contains(">UAV 0<") && !text.contains(">UAV 149<"), "no entry a UAV");
    assert!(render(&svg, &dir.join("fleet_of_150.png")) > 0.005);
}

/// Every file under `dir`, by relative path, with its bytes.
fn snapshot(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap())
        })
        .collect()
}

/// Issue 31, outputs as a set: `report --plots` replaces the figures folder as a whole. A
/// report killed while it draws leaves the earlier figures whole; the next one removes what
/// the killed one left, and no figure of a metric the experiment no longer reports survives.
#[test]
fn report_plots_replace_the_earlier_figures_as_a_set() {
    let work =
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-plot-set-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).unwrap();
    std::fs::copy(root().join("scenarios/demo.ron"), work.join("demo.ron")).unwrap();
    let experiment = |metrics: &str| {
        format!(r#"(name: "plot_set", scenarios: ["demo.ron"], seeds: List([1]), metrics: [{metrics}])"#)
    };
    std::fs::write(work.join("exp.ron"), experiment(r#""path_length", "arrival_time_s", "crashes", "min_clearance""#))
        .unwrap();
    let (exp, out, plots) = (work.join("exp.ron"), work.join("out"), work.join("plots"));
    sortie(&["batch", exp.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let results = out.join("results.jsonl");
    let template: serde_json::Value =
        serde_json::from_str(std::fs::read_to_string(&results).unwrap().lines().next().unwrap()).unwrap();
    let grow = |runs: u64| {
        let mut s = String::new();
        for seed in 1..=runs {
            let mut line = template.clone();
            line["seed"] = seed.into();
            s.push_str(&serde_json::to_string(&line).unwrap());
            s.push('\n');
        }
        std::fs::write(&results, s).unwrap();
    };
    grow(20);
    sortie(&["report", out.to_str().unwrap(), format!("--plots={}", plots.display()).as_str()]);
    let old = snapshot(&plots);
    let names: Vec<&str> = old.keys().map(String::as_str).collect();
    assert_eq!(names, [".sortie-set", "arrival_time_s.svg", "crashes.svg", "min_clearance.svg", "path_length.svg"]);

    std::fs::write(out.join("experiment.ron"), experiment(r#""success""#)).unwrap();
    grow(20_000);
    let mut child = Command::new(env!("CARGO_BIN_EXE_sortie"))
        .args(["report", out.to_str().unwrap(), format!("--plots={}", plots.display()).as_str()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let tmp = work.join(format!(".sortie-tmp-plots-{}", child.id()));
    let started = std::time::Instant::now();
    while !tmp.exists() {
        assert!(child.try_wait().unwrap().is_none(), "the report ended before it could be killed: grow the results");
        assert!(started.elapsed().as_secs() < 120, "no temporary folder after 120 s");
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(old == snapshot(&plots), "after the kill the folder holds the earlier figures, whole");

    let o = Command::new(env!("CARGO_BIN_EXE_sortie"))
        .args(["report", out.to_str().unwrap(), format!("--plots={}", plots.display()).as_str()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!tmp.exists(), "the killed report's folder is removed");
    let names: Vec<String> = snapshot(&plots).into_keys().collect();
    assert_eq!(names, [".sortie-set", "success.svg"], "none of the earlier figures is left");
}

/// Issue 37, part 1: a world plot draws the channels services and planners record, from the
/// replay alone: a cachho replay its radio links, an MPC replay its believed circles (each a
/// dashed layer group with lines in it; MPC's groups too), and a 100 km world gets km axes, not `100000`.
#[test]
fn world_plots_draw_the_recorded_layers_and_km_axes() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-layers-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (replay, layer) in [
        ("paper001_cachho", "/links"),
        ("paper000_mpc_cross", "/beliefs"),
        ("paper000_mpc_two_flights", "/mpc/group_links"),
    ] {
        let svg = dir.join(format!("{replay}.svg"));
        sortie(&[
            "plot",
            root().join("replays").join(format!("{replay}.mcap")).to_str().unwrap(),
            "--out",
            svg.to_str().unwrap(),
        ]);
        let text = std::fs::read_to_string(&svg).unwrap();
        let group = text
            .split(&format!("<g class=\"layer {layer}\">"))
            .nth(1)
            .unwrap_or_else(|| panic!("{replay}: no {layer} layer"));
        let group = group.split("</g>").next().unwrap();
        assert!(group.matches("<polyline").count() >= 3, "{replay}: the {layer} layer has lines:\n{group:.300}");
        assert!(group.contains("stroke-dasharray"), "{replay}: layers are dashed");
        assert!(text.contains(&format!("{layer} at the same ticks")), "{replay}: the legend names the layer");
        let share = render(&svg, &dir.join(format!("{replay}.png")));
        assert!(share > 0.01, "{replay}: something is drawn");
    }
    let cachho = std::fs::read_to_string(dir.join("paper001_cachho.svg")).unwrap();
    assert!(cachho.contains("x (km)") && !cachho.contains(">100000<"), "a 100 km world is labelled in km");
    let mpc = std::fs::read_to_string(dir.join("paper000_mpc_cross.svg")).unwrap();
    assert!(mpc.contains("x (m)"), "a 1 km world stays in m");
}

/// Every `<text>` of an SVG as (x, y, font size, anchor, rotation in degrees, text), for the
/// fit check below (sortie's own SVG writer puts each text element on one line).
fn texts(svg: &str) -> Vec<(f64, f64, f64, String, f64, String)> {
    let attr = |el: &str, name: &str| -> Option<String> {
        let start = el.find(&format!(" {name}=\""))? + name.len() + 3;
        Some(el[start..].split('"').next()?.to_owned())
    };
    svg.lines()
        .filter(|l| l.trim_start().starts_with("<text"))
        .map(|l| {
            let num = |name: &str| attr(l, name).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
            let rotation = attr(l, "transform")
                .and_then(|t| t.strip_prefix("rotate(").and_then(|r| r.split(' ').next().and_then(|d| d.parse().ok())))
                .unwrap_or(0.0);
            let body = l.split_once('>').map_or("", |(_, rest)| rest).rsplit_once("</text>").map_or("", |(b, _)| b);
            let text = body.replace("&amp;", "&").replace("&lt;", "<").replace("&gt;", ">");
            (
                num("x"),
                num("y"),
                num("font-size"),
                attr(l, "text-anchor").unwrap_or_else(|| "start".into()),
                rotation,
                text,
            )
        })
        .collect()
}

/// The texts whose box (0.6 em a character, DejaVu Sans' mean advance being ~0.55 em, one em
/// high, rotated as drawn) leaves the view box.
fn texts_outside(svg: &str) -> Vec<String> {
    let dims = |name: &str| {
        let head = svg.split_once("<svg").map_or("", |(_, r)| r).split_once('>').map_or("", |(h, _)| h);
        head.split(&format!(" {name}=\""))
            .nth(1)
            .and_then(|v| v.split('"').next())
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap()
    };
    let (w, h) = (dims("width"), dims("height"));
    let mut out = Vec::new();
    for (x, y, size, anchor, deg, text) in texts(svg) {
        let len = 0.6 * size * text.chars().count() as f64;
        let x0 = match anchor.as_str() {
            "middle" => -len / 2.0,
            "end" => -len,
            _ => 0.0,
        };
        let (s, c) = (libm::sin(deg.to_radians()), libm::cos(deg.to_radians()));
        let corners = [(x0, 0.0), (x0 + len, 0.0), (x0, -size), (x0 + len, -size)];
        for (dx, dy) in corners {
            let (px, py) = (x + dx * c - dy * s, y + dx * s + dy * c);
            if !(-0.5..=w + 0.5).contains(&px) || !(-0.5..=h + 0.5).contains(&py) {
                out.push(format!("{text:?} at ({x:.0}, {y:.0}) reaches ({px:.0}, {py:.0}) outside {w:.0} × {h:.0}"));
                break;
            }
        }
    }
    out
}

/// Issue 37, part 4: a report's box plots keep every text inside the picture with 2 and with
/// 12 groups, name the colours in a legend, list "◆: paper" only where a paper value exists,
/// and mark groups with runs that did not succeed; rendered to PNG by resvg.
#[test]
fn box_plots_fit_their_text_at_2_and_12_groups_with_a_colour_legend() {
    let work = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-boxes-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).unwrap();
    std::fs::copy(root().join("scenarios/demo.ron"), work.join("demo.ron")).unwrap();
    for groups in [2usize, 12] {
        let speeds: Vec<String> = (0..groups).map(|k| format!("{:.1}", 11.0 + 3.0 * k as f64)).collect();
        let exp = work.join(format!("g{groups}.ron"));
        std::fs::write(
            &exp,
            format!(
                r#"(name: "groups{groups}", scenarios: ["demo.ron"], seeds: List([1, 2]),
                    variants: [(path: "uavs[*].planner.Direct.cruise_speed", name: Some("speed"), values: [{}])],
                    metrics: ["path_length", "success"])"#,
                speeds.join(", ")
            ),
        )
        .unwrap();
        let (out, plots) = (work.join(format!("out{groups}")), work.join(format!("plots{groups}")));
        sortie(&["batch", exp.to_str().unwrap(), "--out", out.to_str().unwrap(), "--jobs", "2"]);
        sortie(&["report", out.to_str().unwrap(), &format!("--plots={}", plots.display())]);
        let svg = std::fs::read_to_string(plots.join("path_length.svg")).unwrap();
        let outside = texts_outside(&svg);
        assert!(outside.is_empty(), "{groups} groups: {outside:#?}");
        let labels = texts(&svg);
        for speed in &speeds {
            assert!(
                labels.iter().any(|t| t.5 == format!("speed={speed}")),
                "{groups} groups: legend entry speed={speed}"
            );
        }
        assert!(!svg.contains("◆: paper"), "no paper value, no paper marker in the key");
        render(&plots.join("path_length.svg"), &work.join(format!("boxes{groups}.png")));
    }
}
