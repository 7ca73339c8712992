//! A run as an MCAP file (`run.mcap`): the [`crate::Topic`] channels with JSON messages and
//! `jsonschema` schemas, timestamps in simulated time (ns from the run's start), the URDF as
//! an attachment (`panda.urdf`) and on `/robot_description`, and a metadata record `rtlplan`
//! (scenario, formula, rates).
//!
//! Owns [`write_run`] only: the messages come from [`Encoder`]. Chunks are LZ4-compressed
//! (the `mcap` crate's `lz4` feature; Foxglove and the Python `mcap` reader decode it). Messages are written in time order; per channel the sequence numbers count
//! from 0. Must not run the session.

use std::collections::BTreeMap;
use std::io::Cursor;

use mcap::records::MessageHeader;
use mcap::{Attachment, WriteOptions, Writer};

use rtlplan_robot::PANDA_URDF;
use rtlplan_runtime::record::TraceRow;
use rtlplan_runtime::{Description, Notification};

use crate::Error;
use crate::channels::{Encoder, SCENE_HZ, Topic, log_entry, robot_description};
use crate::time::nanos;

fn err(e: mcap::McapError) -> Error {
    Error::Mcap(e.to_string())
}

/// Messages per second of `topic` in a file whose rows come at `trace_hz` (0 = irregular).
pub fn topic_rate_hz(topic: Topic, trace_hz: u32) -> u32 {
    match topic {
        Topic::Scene => SCENE_HZ.min(trace_hz),
        Topic::Log | Topic::RobotDescription => 0,
        _ => trace_hz,
    }
}

/// The MCAP bytes of one run: its trace rows (at `description.rates.trace_hz`) and its
/// notifications (in time order, as the batch runner keeps them).
pub fn write_run(
    description: &Description,
    rows: &[TraceRow],
    notifications: &[Notification],
) -> Result<Vec<u8>, Error> {
    let encoder = Encoder::new(description)?;
    let trace_hz = description.rates.trace_hz.max(1);
    let scene_every = (trace_hz / SCENE_HZ.min(trace_hz)).max(1) as usize;
    let opts = WriteOptions::new()
        .compression(Some(mcap::Compression::Lz4))
        .profile("")
        .library(concat!("rtlplan ", env!("CARGO_PKG_VERSION")));
    let mut w = Writer::with_options(Cursor::new(Vec::new()), opts).map_err(err)?;
    let mut ids = [0u16; Topic::ALL.len()];
    let mut seq = [0u32; Topic::ALL.len()];
    for t in Topic::ALL {
        let s = t.schema();
        let schema_id = w
            .add_schema(s.name(), "jsonschema", s.schema_text().as_bytes())
            .map_err(err)?;
        let mut meta = BTreeMap::new();
        meta.insert(
            "rate_hz".to_string(),
            topic_rate_hz(t, trace_hz).to_string(),
        );
        ids[t.index()] = w
            .add_channel(schema_id, t.name(), "json", &meta)
            .map_err(err)?;
    }
    let mut put = |w: &mut Writer<Cursor<Vec<u8>>>, t: Topic, t_s: f64, v: &serde_json::Value| {
        let i = t.index();
        let header = MessageHeader {
            channel_id: ids[i],
            sequence: seq[i],
            log_time: nanos(t_s),
            publish_time: nanos(t_s),
        };
        seq[i] += 1;
        w.write_to_known_channel(&header, v.to_string().as_bytes())
    };
    put(&mut w, Topic::RobotDescription, 0.0, &robot_description()).map_err(err)?;
    let mut notes = notifications.iter().peekable();
    for (k, r) in rows.iter().enumerate() {
        while let Some(n) = notes.next_if(|n| note_time_s(n) <= r.t_s) {
            let v = log_entry(&encoder.notification(n));
            put(&mut w, Topic::Log, note_time_s(n), &v).map_err(err)?;
        }
        for t in [
            Topic::Tf,
            Topic::Joints,
            Topic::Tcp,
            Topic::Planner,
            Topic::Barriers,
        ] {
            if let Some(v) = encoder.message(t, r) {
                put(&mut w, t, r.t_s, &v).map_err(err)?;
            }
        }
        if k % scene_every == 0
            && let Some(v) = encoder.message(Topic::Scene, r)
        {
            put(&mut w, Topic::Scene, r.t_s, &v).map_err(err)?;
        }
    }
    for n in notes {
        let v = log_entry(&encoder.notification(n));
        put(&mut w, Topic::Log, note_time_s(n), &v).map_err(err)?;
    }
    w.attach(&Attachment {
        log_time: 0,
        create_time: 0,
        name: "panda.urdf".into(),
        media_type: "application/xml".into(),
        data: std::borrow::Cow::Borrowed(PANDA_URDF.as_bytes()),
    })
    .map_err(err)?;
    let mut meta = BTreeMap::new();
    meta.insert("scenario".into(), description.scenario.clone());
    meta.insert("formula".into(), description.formula.clone());
    meta.insert("trace_hz".into(), trace_hz.to_string());
    meta.insert(
        "scene_hz".into(),
        topic_rate_hz(Topic::Scene, trace_hz).to_string(),
    );
    meta.insert("root_frame".into(), encoder.root_frame().to_string());
    meta.insert(
        "time".into(),
        "simulated seconds since the run's start".into(),
    );
    w.write_metadata(&mcap::records::Metadata {
        name: "rtlplan".into(),
        metadata: meta,
    })
    .map_err(err)?;
    w.finish().map_err(err)?;
    Ok(w.into_inner().into_inner())
}

fn note_time_s(n: &Notification) -> f64 {
    match n {
        Notification::PlanChanged { t_s, .. }
        | Notification::BehaviourSwitched { t_s, .. }
        | Notification::Event { t_s, .. }
        | Notification::PropositionChanged { t_s, .. }
        | Notification::DeadlineMissed { t_s, .. }
        | Notification::Deadlock { t_s, .. }
        | Notification::QpFailure { t_s } => *t_s,
    }
}
