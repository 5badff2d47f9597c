//! The Foxglove Studio layout shipped in `tools/foxglove/sortie.json` (issue 37, part 3): a 3D
//! scene of every scene channel, per-UAV speed and turn-rate plots from `/sortie/state`, and the
//! event and metrics messages. Checked against the shipped golden replays: every topic it names
//! is a channel of at least one of them, the state fields it plots are in the state schema,
//! and each golden's scene channels are all in the 3D panel.

use std::collections::BTreeSet;
use std::path::PathBuf;

use sortie_engine::replay::read::Replay;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_foxglove_layout_names_only_channels_the_replays_have() {
    let layout: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root().join("tools/foxglove/sortie.json")).unwrap()).unwrap();
    let panels = layout["configById"].as_object().expect("configById");
    let three_d = panels.iter().find(|(id, _)| id.starts_with("3D!")).expect("a 3D panel").1;
    assert_eq!(three_d["followTf"], "world", "the display frame is the replays' world frame");
    let scene: BTreeSet<String> = three_d["topics"].as_object().unwrap().keys().cloned().collect();
    let mut paths: Vec<String> = Vec::new();
    for (id, config) in panels {
        if id.starts_with("Plot!") {
            paths.extend(config["paths"].as_array().unwrap().iter().map(|p| p["value"].as_str().unwrap().to_owned()));
        }
        if id.starts_with("RawMessages!") {
            paths.push(config["topicPath"].as_str().unwrap().to_owned());
        }
    }
    // Every panel id in the layout tree has a config.
    let tree = layout["layout"].to_string();
    for id in panels.keys() {
        assert!(tree.contains(&format!("\"{id}\"")), "{id} is configured but not placed");
    }

    let mut channels: BTreeSet<String> = BTreeSet::new();
    let mut scene_channels: BTreeSet<String> = BTreeSet::new();
    for entry in std::fs::read_dir(root().join("replays")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "mcap") {
            let r = Replay::parse(&std::fs::read(&path).unwrap()).unwrap();
            for (topic, schema) in &r.channels {
                channels.insert(topic.clone());
                if schema == "foxglove.SceneUpdate" || schema == "foxglove.PointCloud" {
                    scene_channels.insert(topic.clone());
                }
            }
        }
    }
    for topic in
        scene.iter().chain(paths.iter().map(|p| p.split('.').next().unwrap().to_owned()).collect::<Vec<_>>().iter())
    {
        assert!(channels.contains(topic), "the layout names {topic}, which no shipped replay has ({channels:?})");
    }
    let missing: Vec<&String> = scene_channels.difference(&scene).collect();
    assert!(missing.is_empty(), "scene channels of the shipped replays the 3D panel leaves out: {missing:?}");
    let schema = String::from_utf8_lossy(sortie_engine::replay::Topic::State.schema().data).into_owned();
    for path in paths.iter().filter(|p| p.starts_with("/sortie/state.")) {
        let field = path.rsplit('.').next().unwrap();
        assert!(path.contains(".uavs[") && schema.contains(field), "{path}: no such field in sortie.UavStates");
    }
}
