//! The one thread that owns the node's state ([`Shared`]: the session, the
//! parameters, the TF frames, the sequence, the later objects). Services,
//! subscribers, the sequence follower and the parameter callbacks never
//! touch it: they send it commands over a channel ([`StateOwner::with`]),
//! which it runs one at a time, in the order they were sent, each to its
//! end. After a command that wrote the state the owner swaps in the guidance
//! loop's snapshot ([`LoopFeed::republish`]), so snapshots follow the
//! state's order and the loop never waits for the owner; it is in before
//! the command's sender goes on.
//!
//! Heavy work stays with the sender: a request is parsed, checked and
//! solved before its command is sent, and the command only installs the
//! result (`install_if_current` refuses it when the task changed meanwhile).

use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};

use super::feed::LoopFeed;
use super::Shared;

/// A command: runs on the state in the owner's thread.
type Command = Box<dyn FnOnce(&mut Owned<'_>) + Send>;

thread_local! {
    /// This thread is the owner (a command that sent another one would
    /// wait for itself).
    static ON_OWNER: Cell<bool> = const { Cell::new(false) };
}

/// The sending side of the owner thread.
#[derive(Debug)]
pub struct StateOwner {
    commands: mpsc::Sender<Command>,
    busy: Arc<AtomicBool>,
}

impl StateOwner {
    /// Starts the owner thread with `shared`, republishing into `feed`.
    /// It ends when the last sender is dropped.
    ///
    /// # Panics
    /// When the operating system refuses a thread (at start-up).
    pub fn spawn(shared: Shared, feed: Arc<LoopFeed>) -> Self {
        let (commands, inbox) = mpsc::channel::<Command>();
        let busy = Arc::new(AtomicBool::new(false));
        let flag = busy.clone();
        std::thread::Builder::new()
            .name("pmf-state".into())
            .spawn(move || own(shared, &feed, &inbox, &flag))
            .expect("the state owner's thread");
        StateOwner { commands, busy }
    }

    /// Runs `f` on the state in the owner's thread and returns what it
    /// returned, after every command sent before it. Blocks the caller for
    /// the queue and `f` itself (microseconds: commands only read or
    /// install).
    ///
    /// # Panics
    /// When called from a command (it would wait for itself), or when `f`
    /// panicked: the caller fails as it would have with the state in its
    /// own hands, and the owner keeps serving.
    pub fn with<R: Send + 'static>(
        &self,
        f: impl FnOnce(&mut Owned<'_>) -> R + Send + 'static,
    ) -> R {
        assert!(
            !ON_OWNER.with(Cell::get),
            "a state command sent another one: it would wait for itself"
        );
        let (reply, answer) = mpsc::sync_channel(1);
        let command: Command = Box::new(move |st| {
            let r = f(st);
            // The snapshot is in before the caller goes on.
            st.commit();
            let _ = reply.send(r);
        });
        self.commands
            .send(command)
            .expect("the state owner runs while its sender lives");
        answer
            .recv()
            .unwrap_or_else(|_| panic!("a state command panicked (logged by the owner)"))
    }

    /// The owner is running a command now.
    pub fn busy(&self) -> bool {
        self.busy.load(Ordering::Relaxed)
    }
}

/// The owner thread: runs commands until every sender is gone.
fn own(mut shared: Shared, feed: &LoopFeed, inbox: &mpsc::Receiver<Command>, busy: &AtomicBool) {
    ON_OWNER.with(|o| o.set(true));
    for command in inbox {
        busy.store(true, Ordering::Relaxed);
        let mut owned = Owned {
            shared: &mut shared,
            feed,
            changed: false,
        };
        let ran = catch_unwind(AssertUnwindSafe(|| command(&mut owned)));
        owned.commit();
        busy.store(false, Ordering::Relaxed);
        if ran.is_err() {
            log::error!("a state command panicked; the state is kept as the command left it");
        }
    }
}

/// The state as a command sees it; writing through it swaps in the loop's
/// snapshot once the command ends.
pub struct Owned<'a> {
    shared: &'a mut Shared,
    feed: &'a LoopFeed,
    changed: bool,
}

impl Owned<'_> {
    /// The loop's inputs (to count a dropped input).
    pub fn feed(&self) -> &LoopFeed {
        self.feed
    }

    /// Swaps in the loop's snapshot if the state was written.
    fn commit(&mut self) {
        if std::mem::take(&mut self.changed) {
            self.feed.republish(self.shared);
        }
    }
}

impl std::ops::Deref for Owned<'_> {
    type Target = Shared;
    fn deref(&self) -> &Shared {
        self.shared
    }
}

impl std::ops::DerefMut for Owned<'_> {
    fn deref_mut(&mut self) -> &mut Shared {
        self.changed = true;
        self.shared
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::NodeParams;

    fn owner() -> (StateOwner, Arc<LoopFeed>) {
        let shared = Shared::new(NodeParams::default());
        let feed = Arc::new(LoopFeed::new(&shared));
        (StateOwner::spawn(shared, feed.clone()), feed)
    }

    #[test]
    fn commands_run_in_order_and_a_write_swaps_the_snapshot_in() {
        let (owner, feed) = owner();
        let before = feed.guided.load_full();
        let read = owner.with(|st| st.params.guidance_enabled);
        assert!(
            Arc::ptr_eq(&before, &feed.guided.load_full()),
            "a read swapped"
        );
        owner.with(move |st| st.params.guidance_enabled = !read);
        assert!(
            !Arc::ptr_eq(&before, &feed.guided.load_full()),
            "a write did not swap"
        );
        assert_eq!(feed.guided.load().enabled, !read);
        let order: Vec<u32> = (0..100).map(|k| owner.with(move |_| k)).collect();
        assert_eq!(order, (0..100).collect::<Vec<_>>());
    }

    #[test]
    fn a_command_that_panics_fails_its_caller_and_the_owner_keeps_serving() {
        let (owner, _) = owner();
        let owner = Arc::new(owner);
        let o = owner.clone();
        let failed = std::thread::spawn(move || o.with(|_| -> u8 { panic!("a bug") })).join();
        assert!(failed.is_err());
        assert_eq!(owner.with(|_| 7), 7);
    }
}
