//! The session's workers: its own rayon pool ([`LocalPool`]) and worker processes
//! ([`RemoteLink`]) launched from a command template ([`WorkerCommand`]: `freeform worker`,
//! or `ssh HOST freeform worker`, so SSH does authentication and encryption and the session
//! listens on no port). Each process gets a writer thread (frames to its stdin) and a reader
//! thread (frames from its stdout, decoded into events for the session thread).

use std::io::{BufReader, BufWriter, Write};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use crossbeam::channel::{Sender, unbounded};

use super::SessionError;
use super::job::{GenContext, Job};
use super::protocol::{FromWorker, MAX_FROM_WORKER, read_frame, write_frame};

/// What a worker tells the session thread.
pub(crate) enum Event {
    Message { id: usize, msg: FromWorker, bytes: u64 },
    Gone { id: usize, reason: String },
}

/// A command that starts a worker speaking the protocol on its stdin and stdout.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WorkerCommand {
    pub program: String,
    pub args: Vec<String>,
}

impl WorkerCommand {
    /// Splits a template such as `ssh render7 freeform worker` into words; single and double
    /// quotes group words (`ssh host 'freeform worker --threads 8'`), as in a POSIX shell
    /// without expansions.
    pub fn parse(template: &str) -> Result<Self, SessionError> {
        let mut words = Vec::new();
        let (mut cur, mut quote, mut any) = (String::new(), None::<char>, false);
        for c in template.chars() {
            match (quote, c) {
                (Some(q), c) if c == q => quote = None,
                (Some(_), c) => cur.push(c),
                (None, '\'' | '"') => {
                    quote = Some(c);
                    any = true;
                }
                (None, c) if c.is_whitespace() => {
                    if any || !cur.is_empty() {
                        words.push(std::mem::take(&mut cur));
                    }
                    any = false;
                }
                (None, c) => cur.push(c),
            }
        }
        if quote.is_some() {
            return Err(SessionError::BadCommand(format!("unclosed quote in `{template}`")));
        }
        if any || !cur.is_empty() {
            words.push(cur);
        }
        let mut it = words.into_iter();
        let program = it.next().ok_or_else(|| SessionError::BadCommand("an empty worker command".into()))?;
        Ok(Self { program, args: it.collect() })
    }

    pub fn label(&self) -> String {
        std::iter::once(self.program.as_str()).chain(self.args.iter().map(String::as_str)).collect::<Vec<_>>().join(" ")
    }
}

/// The session's own threads, counted as one more worker.
pub(crate) struct LocalPool {
    pool: rayon::ThreadPool,
}

impl LocalPool {
    pub fn new(threads: usize) -> Result<Self, SessionError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("session-{i}"))
            .build()
            .map_err(|e| SessionError::Pool(e.to_string()))?;
        Ok(Self { pool })
    }

    /// Traces `job` unless its generation has been superseded by the time a thread takes it
    /// (then it is skipped: a change costs at most the tiles already being traced).
    pub fn submit(&self, id: usize, job: Job, ctx: Arc<GenContext>, current: Arc<AtomicU64>, events: Sender<Event>) {
        self.pool.spawn_fifo(move || {
            let msg = if current.load(Ordering::Acquire) != job.generation {
                FromWorker::Skipped(job)
            } else {
                FromWorker::Tile(ctx.run(job))
            };
            let _ = events.send(Event::Message { id, msg, bytes: 0 });
        });
    }
}

/// A running worker process.
pub(crate) struct RemoteLink {
    child: Child,
    frames: Option<Sender<Arc<Vec<u8>>>>,
    pub bytes_sent: Arc<AtomicU64>,
}

fn writer(stdin: ChildStdin, frames: crossbeam::channel::Receiver<Arc<Vec<u8>>>, sent: Arc<AtomicU64>) {
    let mut w = BufWriter::with_capacity(1 << 16, stdin);
    while let Ok(f) = frames.recv() {
        let mut batch = vec![f];
        batch.extend(frames.try_iter());
        for f in batch {
            if write_frame(&mut w, &f).is_err() {
                return; // the reader reports why the worker went
            }
            sent.fetch_add(f.len() as u64 + 4, Ordering::Relaxed);
        }
        if w.flush().is_err() {
            return;
        }
    }
}

impl RemoteLink {
    pub fn spawn(id: usize, cmd: &WorkerCommand, events: Sender<Event>) -> Result<Self, SessionError> {
        let mut child = Command::new(&cmd.program)
            .args(&cmd.args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| SessionError::Spawn { command: cmd.label(), reason: e.to_string() })?;
        let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
            let _ = child.kill();
            return Err(SessionError::Spawn { command: cmd.label(), reason: "no pipes".into() });
        };
        let (tx, rx) = unbounded();
        let bytes_sent = Arc::new(AtomicU64::new(0));
        let sent = bytes_sent.clone();
        std::thread::Builder::new()
            .name(format!("worker-{id}-out"))
            .spawn(move || writer(stdin, rx, sent))
            .map_err(|e| SessionError::Spawn { command: cmd.label(), reason: e.to_string() })?;
        std::thread::Builder::new()
            .name(format!("worker-{id}-in"))
            .spawn(move || {
                let mut r = BufReader::with_capacity(1 << 16, stdout);
                loop {
                    let ev = match read_frame(&mut r, MAX_FROM_WORKER) {
                        Ok(None) => Event::Gone { id, reason: "it closed its output (exited)".into() },
                        Ok(Some(f)) => match FromWorker::decode(&f) {
                            Ok(msg) => Event::Message { id, msg, bytes: f.len() as u64 + 4 },
                            Err(e) => Event::Gone { id, reason: format!("malformed message: {e}") },
                        },
                        Err(e) => Event::Gone { id, reason: format!("malformed message: {e}") },
                    };
                    let gone = matches!(ev, Event::Gone { .. });
                    if events.send(ev).is_err() || gone {
                        return;
                    }
                }
            })
            .map_err(|e| SessionError::Spawn { command: cmd.label(), reason: e.to_string() })?;
        Ok(Self { child, frames: Some(tx), bytes_sent })
    }

    /// Queues a frame for the worker; a dead worker's frames are dropped (its reader reports).
    pub fn send(&self, frame: Arc<Vec<u8>>) {
        if let Some(tx) = &self.frames {
            let _ = tx.send(frame);
        }
    }

    /// Closes the worker's input (a polite worker exits), then kills it.
    pub fn kill(&mut self) -> String {
        self.frames = None;
        let _ = self.child.kill();
        match self.child.wait() {
            Ok(s) => s.to_string(),
            Err(e) => e.to_string(),
        }
    }

    /// The exit status if the process has ended.
    pub fn exit_status(&mut self) -> Option<String> {
        self.child.try_wait().ok().flatten().map(|s| s.to_string())
    }

    /// Sends `bye` if given, closes the worker's input and gives it `grace` to exit before
    /// killing it; returns how it ended.
    pub fn close(&mut self, bye: Option<Arc<Vec<u8>>>, grace: std::time::Duration) -> String {
        if let Some(b) = bye {
            self.send(b);
        }
        self.frames = None;
        let t0 = std::time::Instant::now();
        while t0.elapsed() < grace {
            if let Some(s) = self.exit_status() {
                return s;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        self.kill()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_templates_split_like_a_shell() {
        let c = WorkerCommand::parse("ssh render7 'freeform worker --threads 8'").expect("parse");
        assert_eq!(c.program, "ssh");
        assert_eq!(c.args, ["render7", "freeform worker --threads 8"]);
        let c = WorkerCommand::parse("  freeform   worker \"\" ").expect("parse");
        assert_eq!(c.args, ["worker", ""]);
        assert!(WorkerCommand::parse("   ").is_err());
        assert!(WorkerCommand::parse("ssh 'x").is_err());
    }
}
