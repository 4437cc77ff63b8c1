//! The native explorer's solver thread: owns a [`Session`], takes [`Command`]s
//! from a channel and leaves [`Update`]s in a one-place slot (latest frame wins,
//! history rows accumulate), so the UI never waits on the solver.

use crate::session::{Budget, Command, Session, Update};
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, TryRecvError, channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// Wall time the thread steps between two published updates (about 60 per second).
const SLICE: Duration = Duration::from_millis(16);

/// The UI's end of the solver thread.
pub struct SolverThread {
    commands: Sender<Command>,
    slot: Arc<Mutex<Option<Update>>>,
    thread: Option<JoinHandle<()>>,
}

impl SolverThread {
    /// Starts a thread named `spgcrack-solver` on `session`; `wake` is called after
    /// each published update (the UI passes its repaint request).
    pub fn spawn(session: Session, wake: impl Fn() + Send + 'static) -> std::io::Result<SolverThread> {
        let (commands, rx) = channel();
        let slot = Arc::new(Mutex::new(None));
        let out = Arc::clone(&slot);
        let thread =
            std::thread::Builder::new().name("spgcrack-solver".into()).spawn(move || run(session, &rx, &out, &wake))?;
        Ok(SolverThread { commands, slot, thread: Some(thread) })
    }

    /// Sends a command (ignored once the thread has ended).
    pub fn send(&self, command: Command) {
        let _ = self.commands.send(command);
    }

    /// The update published since the last call, if any. Never blocks on the solver
    /// for longer than it takes to move the update out of the slot.
    pub fn take(&self) -> Option<Update> {
        self.slot.lock().map(|mut s| s.take()).unwrap_or(None)
    }
}

impl Drop for SolverThread {
    fn drop(&mut self) {
        // Closing the channel ends the loop after its current slice.
        let (dead, _) = channel();
        self.commands = dead;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn publish(session: &mut Session, slot: &Mutex<Option<Update>>, wake: &dyn Fn()) {
    let update = session.update();
    if let Ok(mut s) = slot.lock() {
        match s.as_mut() {
            Some(old) => old.merge(update),
            None => *s = Some(update),
        }
    }
    wake();
}

fn run(mut session: Session, rx: &Receiver<Command>, slot: &Mutex<Option<Update>>, wake: &dyn Fn()) {
    publish(&mut session, slot, wake);
    let mut changed = true;
    loop {
        // Idle: wait for a command; running: take what is there and step;
        // running but held back by the speed limit: wait a little for a command.
        let first = if session.is_running() && !changed {
            match rx.recv_timeout(Duration::from_millis(5)) {
                Ok(c) => Some(c),
                Err(RecvTimeoutError::Timeout) => None,
                Err(RecvTimeoutError::Disconnected) => return,
            }
        } else if session.is_running() {
            match rx.try_recv() {
                Ok(c) => Some(c),
                Err(TryRecvError::Empty) => None,
                Err(TryRecvError::Disconnected) => return,
            }
        } else {
            match rx.recv_timeout(Duration::from_millis(250)) {
                Ok(c) => Some(c),
                Err(RecvTimeoutError::Timeout) => None,
                Err(RecvTimeoutError::Disconnected) => return,
            }
        };
        if let Some(c) = first {
            session.apply(c);
            while let Ok(c) = rx.try_recv() {
                session.apply(c);
            }
        }
        changed = session.advance(Budget::Wall(SLICE));
        if changed {
            publish(&mut session, slot, wake);
        }
    }
}
