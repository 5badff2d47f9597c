//! `sortie run --live` (issue 37): while the run runs, a Foxglove WebSocket client that
//! subscribes to `/sortie/state` receives exactly the replay's `/sortie/state` messages (bytes
//! and log times, in order), the run ends on its own, and the replay it writes is byte for
//! byte the one `sortie run` writes without `--live`.

use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use tungstenite::client::IntoClientRequest;
use tungstenite::{Message, WebSocket};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Reads the server's text messages until one advertises `topic`; returns its channel id.
fn channel_id(ws: &mut WebSocket<TcpStream>, topic: &str) -> u64 {
    loop {
        if let Message::Text(text) = ws.read().expect("the server speaks") {
            let v: serde_json::Value = serde_json::from_str(&text).unwrap();
            if v["op"] == "advertise"
                && let Some(c) = v["channels"].as_array().unwrap().iter().find(|c| c["topic"] == topic)
            {
                return c["id"].as_u64().unwrap();
            }
        }
    }
}

#[test]
fn a_live_run_streams_its_messages_and_writes_the_same_replay() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sortie-live-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = root().join("scenarios/demo.ron");
    let (live_out, plain_out) = (dir.join("live.mcap"), dir.join("plain.mcap"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_sortie"))
        .args(["run", scenario.to_str().unwrap(), "--live", "127.0.0.1:0", "--live-speed", "0", "--out"])
        .arg(&live_out)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    stderr.read_line(&mut line).unwrap();
    let url =
        line.split_whitespace().find(|w| w.starts_with("ws://")).expect("the URL is printed").trim_end_matches(':');
    let mut request = url.into_client_request().unwrap();
    request.headers_mut().insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let addr = url.trim_start_matches("ws://");
    let stream = TcpStream::connect(addr).unwrap();
    stream.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    let (mut ws, _) = tungstenite::client(request, stream).expect("a Foxglove handshake");
    let id = channel_id(&mut ws, "/sortie/state");
    ws.send(Message::Text(format!(r#"{{"op":"subscribe","subscriptions":[{{"id":7,"channelId":{id}}}]}}"#).into()))
        .unwrap();
    // Binary message data: opcode 1, subscription id (u32 LE), log time (u64 LE), payload.
    let mut received: Vec<(u64, Vec<u8>)> = Vec::new();
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(60) {
        match ws.read() {
            Ok(Message::Binary(b)) if b.first() == Some(&1) => {
                assert_eq!(u32::from_le_bytes(b[1..5].try_into().unwrap()), 7, "our subscription");
                received.push((u64::from_le_bytes(b[5..13].try_into().unwrap()), b[13..].to_vec()));
            }
            Ok(Message::Close(_)) | Err(_) => break,
            Ok(_) => {}
        }
    }
    let status = child.wait().unwrap();
    assert!(status.success(), "the live run ends on its own");
    let bytes = std::fs::read(&live_out).unwrap();
    let recorded: Vec<(u64, Vec<u8>)> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/sortie/state")
        .map(|m| (m.log_time, m.data.to_vec()))
        .collect();
    assert!(recorded.len() >= 10, "{} state messages recorded", recorded.len());
    assert_eq!(received.len(), recorded.len(), "every recorded state message streamed");
    assert!(received == recorded, "the same bytes at the same sim times, in order");
    let plain = Command::new(env!("CARGO_BIN_EXE_sortie"))
        .args(["run", scenario.to_str().unwrap(), "--quiet", "--out"])
        .arg(&plain_out)
        .status()
        .unwrap();
    assert!(plain.success());
    assert!(bytes == std::fs::read(&plain_out).unwrap(), "--live changes no byte of the replay");
    let _ = std::fs::remove_dir_all(&dir);
}
