//! The render thread: owns the scene and one film per half of the image (two in A/B mode),
//! renders 1-spp passes on its own rayon pool through the same [`RenderJob`] as `pathlab render`,
//! and publishes only the latest [`Snapshot`] into a one-value slot (latest wins, no queue). The
//! UI sends [`Command`]s and never renders.
//!
//! In A/B mode the half with fewer samples is rendered next, so the two halves always show equal
//! sample counts (after a restart of one half, that half catches up first).
//!
//! The worker alone decides what a command restarts. It reads commands while a pass runs; one
//! that restarts the half being rendered interrupts the pass at its next row
//! ([`RenderJob::render_pass_cancellable`]) and is handled at once, instead of after the pass. An
//! interrupted pass leaves the film as it was before the pass, so a command that in the end
//! restarts nothing (a scene that fails to load) loses no samples.
//!
//! [`RenderJob`]: pathlab_render::render::RenderJob
//! [`RenderJob::render_pass_cancellable`]: pathlab_render::render::RenderJob::render_pass_cancellable

mod command;
mod curve;
mod render_loop;
mod snapshot;

use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

pub use command::{Command, SceneInfo, SceneRequest, WorkerEvent};
pub use curve::{Curve, CurvePoint};
pub use snapshot::{HalfSnapshot, Snapshot, SnapshotSlot, WorkerStatus};

use command::Inbox;
use render_loop::Worker;

/// How often at most a snapshot is published while rendering, unless set otherwise.
pub const PUBLISH_INTERVAL: Duration = Duration::from_millis(33);

/// Index of half A; B is 1.
pub const HALF_A: usize = 0;
/// Index of half B.
pub const HALF_B: usize = 1;

/// The UI's end of the worker: send commands, read the latest snapshot and the events.
pub struct WorkerHandle {
    inbox: Sender<Inbox>,
    events: Receiver<WorkerEvent>,
    slot: Arc<SnapshotSlot>,
    thread: Option<JoinHandle<()>>,
}

impl WorkerHandle {
    /// Starts the render thread with a pool of `threads` threads (0: one per core), each at
    /// `nice` (Linux: 0 to 19, higher is kinder to the UI; elsewhere ignored).
    pub fn spawn(threads: usize, nice: i32) -> anyhow::Result<Self> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|index| format!("pathlab-render-{index}"))
            .start_handler(move |_| lower_priority(nice))
            .build()?;
        let (inbox, inbox_receiver) = mpsc::channel();
        let (event_sender, events) = mpsc::channel();
        let slot = Arc::new(SnapshotSlot::default());
        let worker = Worker::new(pool, Arc::clone(&slot), event_sender, inbox.clone());
        let thread =
            std::thread::Builder::new().name("pathlab-worker".into()).spawn(move || worker.run(&inbox_receiver))?;
        Ok(Self { inbox, events, slot, thread: Some(thread) })
    }

    /// Sends a command (ignored if the worker has stopped). The worker reads it at once, also
    /// while a pass runs; one that restarts the half being rendered interrupts that pass.
    pub fn send(&self, command: Command) {
        let _ = self.inbox.send(Inbox::Command(command));
    }

    /// The latest snapshot.
    #[must_use]
    pub fn latest(&self) -> Option<Arc<Snapshot>> {
        self.slot.latest()
    }

    /// Blocks until the latest snapshot satisfies `accept` (for tests and the screenshot mode).
    pub fn wait_for(&self, timeout: Duration, accept: impl Fn(&Snapshot) -> bool) -> Option<Arc<Snapshot>> {
        self.slot.wait_for(timeout, accept)
    }

    /// Events that arrived since the last call.
    pub fn events(&self) -> Vec<WorkerEvent> {
        self.events.try_iter().collect()
    }
}

impl Drop for WorkerHandle {
    fn drop(&mut self) {
        // The worker holds a sender of its own (for the end of its passes), so the channel
        // stays open: it is told to stop instead.
        let _ = self.inbox.send(Inbox::Shutdown);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// Lowers the calling thread's scheduling priority to `nice`, so that on a machine with few
/// cores the render threads yield to the UI thread and the compositor: the UI keeps its frame
/// rate, and the render still gets every cycle the UI does not use. On Linux the nice value is
/// per thread; elsewhere this does nothing.
fn lower_priority(nice: i32) {
    #[cfg(target_os = "linux")]
    if nice > 0 {
        // Best effort: without permission the threads simply keep the default priority.
        let _ = rustix::process::setpriority_process(None, nice.min(19));
    }
    #[cfg(not(target_os = "linux"))]
    let _ = nice;
}
