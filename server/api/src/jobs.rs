//! CPU-heavy requests (spec check, analysis, compile, learn) under a budget and concurrency limits.
//!
//! Owns [`Jobs`]: a global cap on jobs running at once and a per-client cap (by peer IP), and
//! [`Jobs::run`], which gives a job a [`Budget`] (the server's time and memory limits), runs it
//! on a thread below the real-time one and cancels the budget when the deadline passes or the request goes
//! away (client disconnect, request timeout), so the work itself stops at its next check
//! instead of outliving its request. Must not know what the work is; the work checks the budget.

use std::collections::HashMap;
use std::net::{IpAddr, SocketAddr};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::extract::{ConnectInfo, FromRequestParts};
use axum::http::request::Parts;
use rtlplan_budget::{Budget, Exhausted};

use crate::error::ApiError;

/// How long after its deadline a job may take to notice it before the request gives up on it
/// (the job is cancelled either way; issue 15 asks for 100 ms).
pub const STOP_GRACE: Duration = Duration::from_millis(100);

/// The client a request comes from (peer IP; unspecified when the server runs without
/// connect info, as in router-level tests).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Client(pub IpAddr);

impl<S: Send + Sync> FromRequestParts<S> for Client {
    type Rejection = std::convert::Infallible;

    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, Self::Rejection> {
        let ip = parts
            .extensions
            .get::<ConnectInfo<SocketAddr>>()
            .map_or(IpAddr::from([0, 0, 0, 0]), |c| c.0.ip());
        Ok(Client(ip))
    }
}

/// Running jobs, globally and per client.
pub struct Jobs {
    max_running: usize,
    max_per_client: usize,
    state: Mutex<Running>,
}

#[derive(Default)]
struct Running {
    total: usize,
    by_client: HashMap<IpAddr, usize>,
}

/// A job's slot, released when the blocking work ends (not when the request does).
struct Slot {
    jobs: Arc<Jobs>,
    client: IpAddr,
}

impl Drop for Slot {
    fn drop(&mut self) {
        let mut s = self.jobs.state.lock().unwrap_or_else(|p| p.into_inner());
        s.total = s.total.saturating_sub(1);
        if let Some(n) = s.by_client.get_mut(&self.client) {
            *n = n.saturating_sub(1);
            if *n == 0 {
                s.by_client.remove(&self.client);
            }
        }
    }
}

/// Cancels the budget when dropped: the request future ending for any reason stops the work.
struct CancelOnDrop(Budget);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.cancel();
    }
}

/// The error a job that ran out of budget answers with (422: this input costs more than the
/// server allows; the message names the limit).
pub fn exhausted(what: &str, e: &Exhausted) -> ApiError {
    let code = match e {
        Exhausted::Time { .. } => "time_budget_exceeded",
        Exhausted::Memory { .. } => "memory_budget_exceeded",
        Exhausted::Cancelled => "cancelled",
    };
    ApiError::invalid(code, format!("{what} stopped: {e}"))
}

impl Jobs {
    pub fn new(max_running: usize, max_per_client: usize) -> Jobs {
        Jobs {
            max_running: max_running.max(1),
            max_per_client: max_per_client.max(1),
            state: Mutex::default(),
        }
    }

    /// Jobs running now (for metrics and tests).
    pub fn running(&self) -> usize {
        self.state.lock().unwrap_or_else(|p| p.into_inner()).total
    }

    fn take(self: &Arc<Self>, client: IpAddr) -> Result<Slot, ApiError> {
        let mut s = self.state.lock().unwrap_or_else(|p| p.into_inner());
        let mine = s.by_client.get(&client).copied().unwrap_or(0);
        if mine >= self.max_per_client {
            return Err(ApiError::too_many(
                "too_many_jobs",
                format!(
                    "this client already runs {mine} CPU-heavy request(s) (at most {}); wait for it to finish",
                    self.max_per_client
                ),
            ));
        }
        if s.total >= self.max_running {
            return Err(ApiError::too_many(
                "server_busy",
                format!(
                    "the server runs {} CPU-heavy requests (its limit); retry shortly",
                    s.total
                ),
            ));
        }
        s.total += 1;
        *s.by_client.entry(client).or_default() += 1;
        Ok(Slot {
            jobs: self.clone(),
            client,
        })
    }

    /// Run `work` on its own lowered thread (`background.rs`) under a budget of `time` and `max_bytes`. The work must
    /// check the budget in its loops and return `Err(Exhausted)` when it runs out; the request
    /// answers at most [`STOP_GRACE`] after the deadline in any case, and the budget is
    /// cancelled when the request ends so late work stops too. `what` names the job in errors.
    pub async fn run<T, W>(
        self: &Arc<Self>,
        client: Client,
        what: &'static str,
        time: Duration,
        max_bytes: usize,
        work: W,
    ) -> Result<T, ApiError>
    where
        T: Send + 'static,
        W: FnOnce(&Budget) -> Result<T, ApiError> + Send + 'static,
    {
        // The slot moves into the blocking closure: released when the work really ends.
        let slot = self.take(client.0)?;
        let budget = Budget::new(time, max_bytes);
        let guard = CancelOnDrop(budget.clone());
        let job = crate::background::run(move || {
            let _slot = slot;
            work(&budget)
        });
        let out = match tokio::time::timeout(time + STOP_GRACE, job).await {
            Ok(Ok(r)) => r,
            Ok(Err(e)) => Err(ApiError::invalid("job_failed", format!("the {what} {e}"))),
            Err(_) => Err(exhausted(
                what,
                &Exhausted::Time {
                    limit_ms: u64::try_from(time.as_millis()).unwrap_or(u64::MAX),
                },
            )),
        };
        drop(guard);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc;
    use std::time::Instant;

    fn ip(last: u8) -> Client {
        Client(IpAddr::from([10, 0, 0, last]))
    }

    /// Work that only stops when its budget does; reports why (and when) on `tx`.
    fn spin<M: Send + 'static>(
        tx: mpsc::Sender<M>,
        report: fn(&Exhausted) -> M,
    ) -> impl FnOnce(&Budget) -> Result<(), ApiError> + Send + 'static {
        move |b| {
            let e = loop {
                if let Err(e) = b.check() {
                    break e;
                }
                std::hint::spin_loop();
            };
            let _ = tx.send(report(&e));
            Err(exhausted("spin", &e))
        }
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn limits_per_client_and_overall() {
        let jobs = Arc::new(Jobs::new(2, 1));
        let (release_tx, release_rx) = mpsc::channel::<()>();
        let release_rx = Arc::new(Mutex::new(release_rx));
        let hold = |rx: Arc<Mutex<mpsc::Receiver<()>>>| {
            move |_: &Budget| -> Result<(), ApiError> {
                let _ = rx.lock().unwrap().recv();
                Ok(())
            }
        };
        let j = jobs.clone();
        let first = tokio::spawn({
            let rx = release_rx.clone();
            async move {
                j.run(ip(1), "job", Duration::from_secs(30), usize::MAX, hold(rx))
                    .await
            }
        });
        while jobs.running() < 1 {
            tokio::task::yield_now().await;
        }
        // The same client again: refused while its first job runs.
        let again = jobs
            .run(
                ip(1),
                "job",
                Duration::from_secs(30),
                usize::MAX,
                |_| Ok(()),
            )
            .await;
        assert_eq!(again.unwrap_err().body.code, "too_many_jobs");
        // Another client: runs (the second global slot).
        let j = jobs.clone();
        let second = tokio::spawn({
            let rx = release_rx.clone();
            async move {
                j.run(ip(2), "job", Duration::from_secs(30), usize::MAX, hold(rx))
                    .await
            }
        });
        while jobs.running() < 2 {
            tokio::task::yield_now().await;
        }
        // A third client: the server is full.
        let third = jobs
            .run(
                ip(3),
                "job",
                Duration::from_secs(30),
                usize::MAX,
                |_| Ok(()),
            )
            .await;
        assert_eq!(third.unwrap_err().body.code, "server_busy");
        release_tx.send(()).unwrap();
        release_tx.send(()).unwrap();
        first.await.unwrap().unwrap();
        second.await.unwrap().unwrap();
        assert_eq!(jobs.running(), 0);
        jobs.run(ip(3), "job", Duration::from_secs(1), usize::MAX, |_| Ok(()))
            .await
            .unwrap();
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_job_that_checks_its_budget_stops_at_the_deadline() {
        let jobs = Arc::new(Jobs::new(2, 2));
        let (tx, rx) = mpsc::channel::<Instant>();
        let t0 = Instant::now();
        let r: Result<(), ApiError> = jobs
            .run(
                ip(1),
                "spin",
                Duration::from_millis(200),
                usize::MAX,
                spin(tx, |_| Instant::now()),
            )
            .await;
        let err = r.unwrap_err();
        assert_eq!(err.body.code, "time_budget_exceeded");
        assert!(err.body.message.contains("200 ms"), "{}", err.body.message);
        let stopped = rx.recv().unwrap();
        assert!(stopped.duration_since(t0) >= Duration::from_millis(200));
        assert_eq!(jobs.running(), 0);
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_request_that_goes_away_cancels_its_job() {
        let jobs = Arc::new(Jobs::new(2, 2));
        let (tx, rx) = mpsc::channel::<Exhausted>();
        let j = jobs.clone();
        let req = tokio::spawn(async move {
            j.run(
                ip(1),
                "spin",
                Duration::from_secs(3600),
                usize::MAX,
                spin(tx, Exhausted::clone),
            )
            .await
        });
        while jobs.running() < 1 {
            tokio::task::yield_now().await;
        }
        req.abort(); // the client disconnected: axum drops the handler future
        let why = rx
            .recv_timeout(Duration::from_secs(30))
            .expect("the job never stopped");
        assert_eq!(why, Exhausted::Cancelled);
        let t = Instant::now();
        while jobs.running() > 0 {
            assert!(
                t.elapsed() < Duration::from_secs(30),
                "the slot was never released"
            );
            tokio::task::yield_now().await;
        }
    }
}
