//! ROS 2 bags: a bag folder (`metadata.yaml` and the `.mcap` files it lists) or a bare
//! `.mcap`, read with the `mcap` crate (zstd and lz4 chunks), `sensor_msgs/msg/JointState`
//! decoded by the crate-internal `cdr` module.
//!
//! One topic ([`ReadOptions::topic`], default `/joint_states`) and one joint
//! ([`ReadOptions::joint`]; default the only joint seen, else an error listing them) give the
//! channels:
//! - `t` (s): `header.stamp` from the first message; where every stamp is zero (a driver that
//!   does not stamp), or some are, the log (receive) time instead, reported;
//! - `q` (rad): the joint's position;
//! - `qdot` (rad/s): its velocity, where every message used has one;
//! - `log_time` (s): the log time from the first message.
//!
//! Messages are put in time order (reported when they were not); messages on the topic without
//! the joint (drivers that split joints over messages) are skipped and counted. Other topics and
//! message types are ignored. A missing topic or joint gets the list of what there is.

use std::collections::BTreeMap;
use std::path::Path;

use super::cdr::{self, JointState};
use super::{Channel, DataError, Format, Locator, ReadOptions, Recording, TimeSource};

/// The magic bytes that start an MCAP file.
pub(crate) const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";
pub(crate) const SQLITE_MESSAGE: &str = "a ROS 2 bag in sqlite3 storage: not supported; convert it to MCAP with `ros2 bag convert` (storage_id: mcap)";
const JOINT_STATE: &str = "sensor_msgs/msg/JointState";
const DEFAULT_TOPIC: &str = "/joint_states";

/// One message's sample of the chosen joint.
struct Sample {
    stamp_ns: i64,
    log_ns: u64,
    q: f64,
    qdot: Option<f64>,
    /// 1-based index among the topic's messages.
    index: u32,
}

#[derive(Default)]
struct Scan {
    /// Topics seen, with their schema names.
    topics: BTreeMap<String, String>,
    /// Joint names seen on the topic.
    joints: Vec<String>,
    samples: Vec<Sample>,
    /// Messages on the topic.
    messages: u32,
    /// Messages on the topic without the joint.
    without_joint: usize,
}

/// One message on a topic.
struct Msg<'a> {
    topic: &'a str,
    schema: &'a str,
    encoding: &'a str,
    log_time: u64,
    data: &'a [u8],
}

/// Calls `each` for every message of an MCAP file, with the sans-io reader of the `mcap` crate.
///
/// Why not `mcap::MessageStream`: it reads chunk contents without a record length limit, so a
/// corrupt length inside a chunk makes it allocate without bound and abort (seen with 0.26 on
/// fuzzed input); the linear reader checks every length against `record_length_limit`.
fn each_message(
    label: &str,
    bytes: &[u8],
    mut each: impl FnMut(Msg<'_>) -> Result<(), DataError>,
) -> Result<(), DataError> {
    use mcap::records::Record;
    use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
    let bad = |e: mcap::McapError, fed: usize, messages: usize| {
        DataError::malformed(
            format!("{label}byte {fed}"),
            format!("not a readable MCAP file after {messages} messages: {e}"),
        )
    };
    let mut messages = 0;
    let limit = bytes.len().saturating_mul(100).clamp(64 << 20, 1 << 30);
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_record_length_limit(limit)
            .with_skip_end_magic(true),
    );
    let mut rest = bytes;
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let mut channels: BTreeMap<u16, (String, String, u16)> = BTreeMap::new();
    while let Some(event) = reader.next_event() {
        let fed = bytes.len() - rest.len();
        match event.map_err(|e| bad(e, fed, messages))? {
            LinearReadEvent::ReadRequest(need) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
            }
            LinearReadEvent::Record { data, opcode } => {
                match mcap::parse_record(opcode, data).map_err(|e| bad(e, fed, messages))? {
                    Record::Schema { header, .. } => {
                        schemas.insert(header.id, header.name);
                    }
                    Record::Channel(c) => {
                        channels.insert(c.id, (c.topic, c.message_encoding, c.schema_id));
                    }
                    Record::Message { header, data } => {
                        let Some((topic, encoding, schema_id)) = channels.get(&header.channel_id)
                        else {
                            continue;
                        };
                        let schema = schemas
                            .get(schema_id)
                            .map(String::as_str)
                            .unwrap_or("(no schema)");
                        messages += 1;
                        each(Msg {
                            topic,
                            schema,
                            encoding,
                            log_time: header.log_time,
                            data: &data,
                        })?;
                    }
                    _ => {}
                }
            }
        }
    }
    Ok(())
}

fn scan_file(
    label: &str,
    bytes: &[u8],
    topic: &str,
    joint: Option<&str>,
    scan: &mut Scan,
) -> Result<(), DataError> {
    each_message(label, bytes, |m| {
        if m.topic != topic {
            if !scan.topics.contains_key(m.topic) {
                scan.topics
                    .insert(m.topic.to_string(), m.schema.to_string());
            }
            return Ok(());
        }
        if m.schema != JOINT_STATE || m.encoding != "cdr" {
            return Err(DataError::Bag(format!(
                "topic {topic} carries {} ({}), not {JOINT_STATE} (cdr)",
                m.schema, m.encoding
            )));
        }
        if !scan.topics.contains_key(topic) {
            scan.topics.insert(topic.to_string(), m.schema.to_string());
        }
        scan.messages += 1;
        let js: JointState = cdr::joint_state(m.data).map_err(|e| {
            DataError::malformed(
                format!("{label}message {} on {topic}", scan.messages),
                e.to_string(),
            )
        })?;
        for n in &js.name {
            if !scan.joints.contains(n) {
                scan.joints.push(n.clone());
            }
        }
        let Some(want) = joint else { return Ok(()) };
        let found = js
            .name
            .iter()
            .position(|n| n == want)
            .and_then(|k| js.position.get(k).map(|&q| (k, q)));
        let Some((k, q)) = found else {
            scan.without_joint += 1;
            return Ok(());
        };
        scan.samples.push(Sample {
            stamp_ns: js.stamp_ns,
            log_ns: m.log_time,
            q,
            qdot: js.velocity.get(k).copied(),
            index: scan.messages,
        });
        Ok(())
    })
}

fn scan_all(
    files: &[(String, Vec<u8>)],
    topic: &str,
    joint: Option<&str>,
) -> Result<Scan, DataError> {
    let mut scan = Scan::default();
    for (label, bytes) in files {
        scan_file(label, bytes, topic, joint, &mut scan)?;
    }
    Ok(scan)
}

fn read_bag(
    source: &str,
    files: &[(String, Vec<u8>)],
    options: &ReadOptions,
    folder: bool,
) -> Result<Recording, DataError> {
    let topic = options.topic.as_deref().unwrap_or(DEFAULT_TOPIC);
    let joint = match &options.joint {
        Some(j) => j.clone(),
        None => only_joint(files, topic)?,
    };
    let mut scan = scan_all(files, topic, Some(&joint))?;
    no_topic(&scan, topic)?;
    if scan.samples.is_empty() {
        return Err(DataError::Bag(format!(
            "no joint '{joint}' on {topic} (joints: {})",
            if scan.joints.is_empty() {
                "none".to_string()
            } else {
                scan.joints.join(", ")
            }
        )));
    }
    let mut notes = Vec::new();
    let time = time_order(&mut scan.samples, &mut notes);
    if scan.without_joint > 0 {
        notes.push(format!(
            "{} messages on {topic} without a position of '{joint}' skipped",
            scan.without_joint
        ));
    }
    let s = &scan.samples;
    let channels = bag_channels(s, time, &joint, &mut notes);
    let others: Vec<&str> = scan
        .topics
        .keys()
        .filter(|t| *t != topic)
        .map(String::as_str)
        .collect();
    notes.insert(0, summary_note(s.len(), &joint, topic, time, &others));
    let index = s.iter().map(|s| s.index).collect();
    Ok(Recording::new(
        source,
        Format::Ros2 {
            folder,
            topic: topic.to_string(),
            joint,
            time,
            messages: s.len(),
        },
        channels,
        Locator::Messages {
            topic: topic.to_string(),
            index,
        },
        notes,
    ))
}

/// The one joint named on `topic` (an error when there is none or several).
fn only_joint(files: &[(String, Vec<u8>)], topic: &str) -> Result<String, DataError> {
    let scan = scan_all(files, topic, None)?;
    no_topic(&scan, topic)?;
    match scan.joints.as_slice() {
        [one] => Ok(one.clone()),
        [] => Err(DataError::Bag(format!(
            "{} messages on {topic} name no joint",
            scan.messages
        ))),
        many => Err(DataError::Bag(format!(
            "several joints on {topic} ({}): choose one with --joint",
            many.join(", ")
        ))),
    }
}

/// The time key of a sample.
fn time_key(time: TimeSource, s: &Sample) -> i128 {
    match time {
        TimeSource::HeaderStamp => s.stamp_ns as i128,
        TimeSource::LogTime => s.log_ns as i128,
    }
}

/// Chooses the time source (header stamps unless some are zero) and puts the samples in its
/// order.
fn time_order(samples: &mut [Sample], notes: &mut Vec<String>) -> TimeSource {
    let zero = samples.iter().filter(|s| s.stamp_ns == 0).count();
    let time = if zero == 0 {
        TimeSource::HeaderStamp
    } else {
        notes.push(format!(
            "{zero} of {} header stamps are zero: time from the log time",
            samples.len()
        ));
        TimeSource::LogTime
    };
    let key = |s: &Sample| time_key(time, s);
    if samples.windows(2).any(|w| key(&w[1]) < key(&w[0])) {
        notes.push("messages put in time order".into());
        samples.sort_by_key(key);
    }
    time
}

/// The channels `t`, `q`, `qdot` (where every message has one) and `log_time` of the samples
/// (not empty, in time order).
fn bag_channels(
    s: &[Sample],
    time: TimeSource,
    joint: &str,
    notes: &mut Vec<String>,
) -> Vec<Channel> {
    let k0 = time_key(time, &s[0]);
    let l0 = s.iter().map(|s| s.log_ns).min().unwrap_or(0);
    let t: Vec<f64> = s
        .iter()
        .map(|s| (time_key(time, s) - k0) as f64 * 1e-9)
        .collect();
    let log: Vec<f64> = s
        .iter()
        .map(|s| (s.log_ns as i128 - l0 as i128) as f64 * 1e-9)
        .collect();
    let mut q = Channel::new("q", Some("rad"), s.iter().map(|s| s.q).collect());
    mark_not_finite(&mut q, "position");
    let mut channels = vec![Channel::new("t", Some("s"), t), q];
    let with_velocity = s.iter().filter(|s| s.qdot.is_some()).count();
    if with_velocity == s.len() {
        let mut d = Channel::new(
            "qdot",
            Some("rad/s"),
            s.iter().map(|s| s.qdot.unwrap_or(f64::NAN)).collect(),
        );
        mark_not_finite(&mut d, "velocity");
        channels.push(d);
    } else if with_velocity > 0 {
        notes.push(format!(
            "velocity of '{joint}' in only {with_velocity} of {} messages: not used",
            s.len()
        ));
    }
    channels.push(Channel::new("log_time", Some("s"), log));
    channels
}

/// Marks the channel's first value that is not finite as its bad cell.
fn mark_not_finite(c: &mut Channel, what: &str) {
    if let Some(row) = c.values.iter().position(|v| !v.is_finite()) {
        c.bad = Some(super::BadCell {
            row,
            problem: format!("{what} {} is not finite", c.values[row]),
        });
    }
}

/// The first note: what was read, and the topics ignored.
fn summary_note(
    messages: usize,
    joint: &str,
    topic: &str,
    time: TimeSource,
    others: &[&str],
) -> String {
    format!(
        "{messages} messages of joint '{joint}' on {topic} ({}), time from the {}{}",
        JOINT_STATE,
        match time {
            TimeSource::HeaderStamp => "header stamps",
            TimeSource::LogTime => "log time",
        },
        if others.is_empty() {
            String::new()
        } else {
            format!("; other topics ignored: {}", others.join(", "))
        }
    )
}

fn no_topic(scan: &Scan, topic: &str) -> Result<(), DataError> {
    if scan.messages > 0 {
        return Ok(());
    }
    let list: Vec<String> = scan
        .topics
        .iter()
        .map(|(t, s)| format!("{t} ({s})"))
        .collect();
    Err(DataError::Bag(format!(
        "no messages on {topic} (topics: {}); choose one with --topic",
        if list.is_empty() {
            "none".to_string()
        } else {
            list.join(", ")
        }
    )))
}

/// Parses a bare MCAP file.
pub fn parse_mcap(
    source: &str,
    bytes: &[u8],
    options: &ReadOptions,
) -> Result<Recording, DataError> {
    let files = [(String::new(), bytes.to_vec())];
    read_bag(source, &files, options, false)
}

/// The data files a `metadata.yaml` lists (`relative_file_paths`), and its storage.
fn listed_files(yaml: &str) -> (Vec<String>, Option<String>) {
    let mut files = Vec::new();
    let mut storage = None;
    let mut in_list = false;
    for line in yaml.lines() {
        let t = line.trim();
        if let Some(v) = t.strip_prefix("storage_identifier:") {
            storage = Some(v.trim().trim_matches(['\'', '"']).to_string());
        }
        if t.starts_with("relative_file_paths:") {
            in_list = true;
            continue;
        }
        if in_list {
            match t.strip_prefix("- ") {
                Some(f) => files.push(f.trim().trim_matches(['\'', '"']).to_string()),
                None => in_list = false,
            }
        }
    }
    (files, storage)
}

/// Reads a ROS 2 bag folder.
pub fn read_folder(path: &Path, options: &ReadOptions) -> Result<Recording, DataError> {
    let source = path.display().to_string();
    let io = |p: &Path, e: std::io::Error| DataError::Io {
        path: p.display().to_string(),
        reason: e.to_string(),
    };
    let meta = path.join("metadata.yaml");
    if !meta.is_file() {
        return Err(DataError::Bag(
            "a folder without metadata.yaml: not a ROS 2 bag folder".into(),
        ));
    }
    let yaml = crate::input::read_to_string(&meta, crate::input::MAX_TEXT_BYTES)
        .map_err(|e| io(&meta, e))?;
    let (mut names, storage) = listed_files(&yaml);
    if storage.as_deref() == Some("sqlite3") {
        return Err(DataError::Bag(SQLITE_MESSAGE.into()));
    }
    if names.is_empty() {
        let dir = std::fs::read_dir(path).map_err(|e| io(path, e))?;
        names = dir
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".mcap"))
            .collect();
        names.sort();
    }
    if let Some(z) = names.iter().find(|n| !n.ends_with(".mcap")) {
        return Err(DataError::Bag(format!(
            "metadata.yaml lists '{z}': only uncompressed .mcap files are read (decompress a file-compressed bag first)"
        )));
    }
    if names.is_empty() {
        return Err(DataError::Bag("metadata.yaml lists no .mcap file".into()));
    }
    let mut files = Vec::new();
    for n in names {
        let p = path.join(&n);
        let bytes =
            crate::input::read(&p, crate::input::MAX_RECORDING_BYTES).map_err(|e| io(&p, e))?;
        files.push((format!("{n}, "), bytes));
    }
    read_bag(&source, &files, options, true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metadata_lists() {
        let (f, s) = listed_files(
            "rosbag2_bagfile_information:\n  relative_file_paths:\n  - a_0.mcap\n  - 'a_1.mcap'\n  storage_identifier: mcap\n",
        );
        assert_eq!(f, ["a_0.mcap", "a_1.mcap"]);
        assert_eq!(s.as_deref(), Some("mcap"));
    }

    #[test]
    fn written_by_the_mcap_crate() {
        use std::borrow::Cow;
        use std::sync::Arc;
        let mut buf = std::io::Cursor::new(Vec::new());
        {
            let mut w = mcap::Writer::new(&mut buf).unwrap();
            let schema = Arc::new(mcap::Schema {
                id: 1,
                name: JOINT_STATE.into(),
                encoding: "ros2msg".into(),
                data: Cow::Borrowed(b""),
            });
            let ch = Arc::new(mcap::Channel {
                id: 0,
                topic: "/joint_states".into(),
                schema: Some(schema),
                message_encoding: "cdr".into(),
                metadata: Default::default(),
            });
            for i in 0..50u32 {
                let names: &[&str] = if i % 2 == 0 { &["a", "b"] } else { &["b", "a"] };
                let (pa, pb) = (i as f64 * 0.1, -(i as f64));
                let pos = if i % 2 == 0 { [pa, pb] } else { [pb, pa] };
                let data = cdr::tests::encode((1, i * 1_000_000), names, &pos, &[]);
                w.write(&mcap::Message {
                    channel: ch.clone(),
                    sequence: i,
                    log_time: 5_000 + u64::from(i),
                    publish_time: 0,
                    data: Cow::Owned(data),
                })
                .unwrap();
            }
            w.finish().unwrap();
        }
        let bytes = buf.into_inner();
        let e = parse_mcap("x.mcap", &bytes, &ReadOptions::default()).unwrap_err();
        assert!(
            e.to_string()
                .contains("several joints on /joint_states (a, b)"),
            "{e}"
        );
        let opts = ReadOptions {
            joint: Some("a".into()),
            ..Default::default()
        };
        let r = parse_mcap("x.mcap", &bytes, &opts).unwrap();
        let t = r.values(0).unwrap();
        assert!((t[10] - 0.010).abs() < 1e-12, "{}", t[10]);
        assert!((r.values(1).unwrap()[10] - 1.0).abs() < 1e-12);
        assert_eq!(r.channels().len(), 3, "no velocity channel");
        let e = parse_mcap(
            "x.mcap",
            &bytes,
            &ReadOptions {
                joint: Some("elbow".into()),
                ..Default::default()
            },
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "no joint 'elbow' on /joint_states (joints: a, b)"
        );
        let e = parse_mcap(
            "x.mcap",
            &bytes,
            &ReadOptions {
                topic: Some("/other".into()),
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("topics: /joint_states (sensor_msgs/msg/JointState)"),
            "{e}"
        );
        // Corruptions: never a panic.
        let mut x: u64 = 88172645463325252;
        for _ in 0..3000 {
            let mut b = bytes.clone();
            for _ in 0..3 {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                let i = (x % b.len() as u64) as usize;
                b[i] = (x >> 48) as u8;
            }
            let _ = parse_mcap("x.mcap", &b, &opts);
        }
        for n in (0..bytes.len()).step_by(7) {
            let _ = parse_mcap("x.mcap", &bytes[..n], &opts);
        }
    }
}
