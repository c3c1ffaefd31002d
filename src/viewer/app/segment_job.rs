//! Auto-segment's background job: [`crate::segment::scene::segment_obstacle`] on its own
//! thread, its events sent over a channel as they happen, so the panel shows each stage as
//! it finishes while the UI keeps drawing (a scan takes from a fraction of a second to
//! many seconds).

use crate::events::{Event, Observer};
use crate::scene::file::ObstacleSpec;
use crate::segment::{SegmentParams, Segmentation};
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, TryRecvError};
use std::time::{Duration, Instant};

/// What the segmenter has reported so far.
#[derive(Clone, Debug, Default)]
pub struct Progress {
    /// Stages finished, with their seconds, in order.
    pub finished: Vec<(String, f64)>,
    /// The stage running now.
    pub running: Option<String>,
    /// Its messages (triangles, components, ...), in order.
    pub messages: Vec<String>,
    /// Parts fitted so far.
    pub parts: usize,
}

impl Progress {
    fn event(&mut self, e: &Event) {
        match e {
            Event::StageStarted { stage } => self.running = Some(stage.clone()),
            Event::StageFinished { stage, seconds } => {
                self.running = None;
                self.finished.push((stage.clone(), *seconds));
            }
            Event::Message { text } => self.messages.push(text.clone()),
            Event::SegmentPart { .. } => self.parts += 1,
            _ => {}
        }
    }
}

enum Msg {
    Event(Event),
    Done(crate::Result<Segmentation>),
}

/// The job's observer: every event goes to the UI thread as it happens.
struct Forward(Sender<Msg>);

impl Observer for Forward {
    fn event(&mut self, e: &Event) {
        let _ = self.0.send(Msg::Event(e.clone()));
    }
}

pub struct SegmentJob {
    /// The obstacle segmented, as it was when the job started (its index then).
    pub obstacle: usize,
    pub spec: ObstacleSpec,
    pub progress: Progress,
    scene_path: PathBuf,
    rx: Receiver<Msg>,
}

impl SegmentJob {
    /// Segments `spec`'s mesh (relative to `scene_path`) on a new thread.
    pub fn spawn(
        obstacle: usize,
        spec: ObstacleSpec,
        scene_path: PathBuf,
        params: SegmentParams,
    ) -> SegmentJob {
        let (tx, rx) = std::sync::mpsc::channel();
        let job_spec = spec.clone();
        let path = scene_path.clone();
        std::thread::spawn(move || {
            let mut obs = Forward(tx.clone());
            let field = format!("obstacles[{obstacle}]");
            let r = crate::segment::scene::segment_obstacle(
                &job_spec, &path, &field, &params, &mut obs,
            );
            let _ = tx.send(Msg::Done(r));
        });
        SegmentJob {
            obstacle,
            spec,
            progress: Progress::default(),
            scene_path,
            rx,
        }
    }

    /// Takes what has arrived without waiting; the result once the job is done.
    pub fn poll(&mut self) -> Option<crate::Result<Segmentation>> {
        loop {
            match self.rx.try_recv() {
                Ok(m) => {
                    if let Some(done) = self.take(m) {
                        return Some(done);
                    }
                }
                Err(TryRecvError::Empty) => return None,
                Err(TryRecvError::Disconnected) => return Some(Err(self.stopped())),
            }
        }
    }

    /// Takes events as they arrive until the result comes or `timeout` has passed.
    pub fn wait(&mut self, timeout: Duration) -> Option<crate::Result<Segmentation>> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.rx.recv_timeout(left) {
                Ok(m) => {
                    if let Some(done) = self.take(m) {
                        return Some(done);
                    }
                }
                Err(RecvTimeoutError::Timeout) => return None,
                Err(RecvTimeoutError::Disconnected) => return Some(Err(self.stopped())),
            }
        }
    }

    /// The thread ended without sending its result (it panicked).
    fn stopped(&self) -> crate::Error {
        crate::Error::field(
            &self.scene_path,
            format!("obstacles[{}].mesh", self.obstacle),
            &self.spec.mesh,
            "the segmentation stopped without an answer",
        )
    }

    fn take(&mut self, m: Msg) -> Option<crate::Result<Segmentation>> {
        match m {
            Msg::Event(e) => {
                self.progress.event(&e);
                None
            }
            Msg::Done(r) => Some(r),
        }
    }
}
