// Starts the real `rtlplan` server for the browser tests: a free loopback port, a fresh temp
// data dir, output captured to a log file; waits for GET /api/health = 200.

import { spawn } from 'node:child_process';
import { createServer } from 'node:net';
import { mkdtempSync, openSync, existsSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';

const repo = resolve(dirname(fileURLToPath(import.meta.url)), '../..');

export function serverBinary() {
  if (process.env.RTLPLAN_BIN) return process.env.RTLPLAN_BIN;
  const target = process.env.CARGO_TARGET_DIR ?? join(repo, 'target');
  return join(target, 'debug', 'rtlplan');
}

export function freePort() {
  return new Promise((res, rej) => {
    const s = createServer();
    s.once('error', rej);
    s.listen(0, '127.0.0.1', () => {
      const { port } = s.address();
      s.close(() => res(port));
    });
  });
}

export class Server {
  constructor({ port, dataDir, logDir, env }) {
    this.port = port;
    this.env = env ?? {};
    this.dataDir = dataDir ?? mkdtempSync(join(tmpdir(), 'rtlplan-data-'));
    this.logDir = logDir;
    this.base = `http://127.0.0.1:${port}`;
    this.proc = null;
    this.starts = 0;
  }

  static async start(opts = {}) {
    const s = new Server({ port: opts.port ?? (await freePort()), ...opts });
    await s.start();
    return s;
  }

  async start(timeoutMs = 120_000) {
    const bin = serverBinary();
    if (!existsSync(bin)) throw new Error(`server binary ${bin} not found (build it with cargo build --bin rtlplan, or set RTLPLAN_BIN)`);
    this.starts++;
    this.logPath = join(this.logDir ?? this.dataDir, `server-${this.starts}.log`);
    const log = openSync(this.logPath, 'a');
    this.proc = spawn(bin, ['serve', '--bind', `127.0.0.1:${this.port}`, '--data-dir', this.dataDir], {
      cwd: repo, stdio: ['ignore', log, log], env: { ...process.env, RUST_BACKTRACE: '1', ...this.env },
    });
    const proc = this.proc;
    let exited = null;
    proc.once('exit', (code, sig) => (exited = `exited with ${code ?? sig}`));
    const t0 = Date.now();
    while (Date.now() - t0 < timeoutMs) {
      if (exited) throw new Error(`server ${exited} before it became healthy; log ${this.logPath}:\n${this.logTail()}`);
      try {
        const r = await fetch(`${this.base}/api/health`);
        if (r.status === 200) return;
      } catch {
        /* not listening yet */
      }
      await new Promise((r) => setTimeout(r, 200));
    }
    throw new Error(`server not healthy after ${timeoutMs} ms; log ${this.logPath}:\n${this.logTail()}`);
  }

  logTail(n = 30) {
    try {
      return readFileSync(this.logPath, 'utf8').split('\n').slice(-n).join('\n');
    } catch {
      return '(no log)';
    }
  }

  async stop() {
    const p = this.proc;
    if (!p || p.exitCode !== null) return;
    const done = new Promise((r) => p.once('exit', r));
    p.kill('SIGTERM');
    const timer = setTimeout(() => p.kill('SIGKILL'), 5000);
    await done;
    clearTimeout(timer);
    this.proc = null;
  }

  async restart() {
    await this.stop();
    await this.start();
  }
}
