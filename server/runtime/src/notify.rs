//! Rare, variable-size notifications, drained by the host through a bounded queue.
//!
//! Owns [`Notification`] and [`NotificationQueue`]. The queue's capacity is fixed at session
//! creation; when the host does not drain it, the oldest notifications are dropped and counted,
//! so a stalled client can never make the real-time thread allocate or block.

use std::collections::VecDeque;

use serde::Serialize;

use crate::event::EventKind;

#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Notification {
    /// The task planner computed a new plan (prefix to an accepting state, then its cycle).
    PlanChanged {
        t_s: f64,
        state: u32,
        prefix: Vec<u32>,
        cycle: Vec<u32>,
        behaviour: Option<u16>,
        /// The plan is the Büchi strategy's walk (false: Algorithm 1's plan, also under a
        /// counting strategy, whose deviations frames flag as `off_plan`).
        strategy_walk: bool,
    },
    /// The executed behaviour changed.
    BehaviourSwitched {
        t_s: f64,
        from: Option<u16>,
        to: Option<u16>,
    },
    /// An event was applied (from a timeline, a live command, or the environment itself).
    Event { t_s: f64, event: EventKind },
    /// An uncontrollable proposition changed value.
    PropositionChanged { t_s: f64, prop: u16, value: bool },
    /// A reach behaviour missed its deadline.
    DeadlineMissed {
        t_s: f64,
        behaviour: u16,
        deadline_s: f64,
    },
    /// No accepting cycle is reachable under the current σ_u; the robot holds.
    Deadlock { t_s: f64, state: u32, sigma_u: u64 },
    /// The motion planner's QP failed; a safe command was used instead.
    QpFailure { t_s: f64 },
}

/// Bounded FIFO; pushes drop the oldest entry when full.
#[derive(Debug)]
pub struct NotificationQueue {
    items: VecDeque<Notification>,
    capacity: usize,
    dropped: u64,
}

impl NotificationQueue {
    pub fn new(capacity: usize) -> NotificationQueue {
        let capacity = capacity.max(1);
        NotificationQueue {
            items: VecDeque::with_capacity(capacity),
            capacity,
            dropped: 0,
        }
    }

    pub fn push(&mut self, n: Notification) {
        if self.items.len() == self.capacity {
            self.items.pop_front();
            self.dropped += 1;
        }
        self.items.push_back(n);
    }

    pub fn pop(&mut self) -> Option<Notification> {
        self.items.pop_front()
    }

    pub fn len(&self) -> usize {
        self.items.len()
    }

    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// How many notifications were dropped because the queue was full.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_queue_drops_oldest_and_counts() {
        let mut q = NotificationQueue::new(2);
        for i in 0..5 {
            q.push(Notification::QpFailure { t_s: i as f64 });
        }
        assert_eq!(q.len(), 2);
        assert_eq!(q.dropped(), 3);
        assert_eq!(q.pop(), Some(Notification::QpFailure { t_s: 3.0 }));
        assert_eq!(q.pop(), Some(Notification::QpFailure { t_s: 4.0 }));
        assert_eq!(q.pop(), None);
    }
}
