// Replay source: plays a finished batch run's trace through the same 'frame' stream the live
// socket feeds, so plots, 3D and automaton views show it unchanged. Owns playback (speed,
// seek, play/pause) and the replay bar; never talks to the live socket.

import { h } from './ui.js';

export class Replay {
  constructor(bus, history, timebase) {
    this.bus = bus;
    this.history = history;
    this.timebase = timebase;
    this.frames = [];
    this.i = 0;
    this.playing = false;
    this.speed = 1;
    this.bar = null;
  }

  /** Start replaying `frames` (normalised, ascending t_s). */
  open(runId, frames, { automaton, scenario } = {}) {
    this.stop();
    this.runId = runId;
    this.frames = frames;
    this.bus.emit('source', { kind: 'replay', runId });
    if (scenario) this.bus.emit('scenario', scenario);
    if (automaton) this.bus.emit('automaton', automaton);
    this.seek(0);
    this.mountBar();
    this.play();
  }

  mountBar() {
    this.bar?.remove();
    const t1 = this.frames.length ? this.frames[this.frames.length - 1].t_s : 0;
    const slider = h('input', { type: 'range', min: 0, max: t1, step: 0.01, value: 0, style: { flex: 1 }, id: 'replay-seek' });
    const playBtn = h('button', { id: 'replay-play' }, 'pause');
    const speed = h('select', {}, ...[0.5, 1, 2, 5, 10, 50].map((s) => h('option', { value: s, selected: s === this.speed }, `${s}×`)));
    const tl = h('span', { class: 'mono', id: 'replay-time' }, '');
    slider.oninput = () => this.seekTime(Number(slider.value));
    playBtn.onclick = () => (this.playing ? this.pause() : this.play());
    speed.onchange = () => (this.speed = Number(speed.value));
    this.bar = h('div', { id: 'replay-bar', class: 'row', style: { padding: '2px 6px', background: '#231a33', borderTop: '1px solid var(--cycle)' } },
      h('span', { class: 'badge replay' }, `replay ${String(this.runId).slice(0, 8)}`), playBtn, speed, slider, tl);
    this.ui = { slider, playBtn, tl, t1 };
    document.getElementById('scene').append(this.bar);
  }

  play() {
    if (!this.frames.length) return;
    if (this.i >= this.frames.length) this.seek(0);
    this.playing = true;
    if (this.ui) this.ui.playBtn.textContent = 'pause';
    this.wall0 = performance.now();
    this.sim0 = this.frames[Math.min(this.i, this.frames.length - 1)].t_s;
    cancelAnimationFrame(this.raf);
    const tick = () => {
      if (!this.playing) return;
      const t = this.sim0 + ((performance.now() - this.wall0) / 1000) * this.speed;
      this.emitUntil(t);
      if (this.i >= this.frames.length) this.pause();
      else this.raf = requestAnimationFrame(tick);
    };
    this.raf = requestAnimationFrame(tick);
  }

  pause() {
    this.playing = false;
    cancelAnimationFrame(this.raf);
    if (this.ui) this.ui.playBtn.textContent = 'play';
  }

  emitUntil(t) {
    let last = null;
    while (this.i < this.frames.length && this.frames[this.i].t_s <= t) {
      last = this.frames[this.i++];
      this.bus.emit('sample', last);
    }
    if (last) {
      this.bus.emit('frame', last);
      if (this.ui) {
        this.ui.slider.value = String(last.t_s);
        this.ui.tl.textContent = `${last.t_s.toFixed(2)} / ${this.ui.t1.toFixed(2)} s`;
      }
    }
  }

  seek(i) {
    this.i = 0;
    this.history.clear();
    this.bus.emit('reset', {});
    this.timebase.reset();
    if (i > 0) this.emitUntil(this.frames[Math.min(i, this.frames.length - 1)].t_s);
  }

  seekTime(t) {
    const wasPlaying = this.playing;
    this.pause();
    this.i = 0;
    this.history.clear();
    this.bus.emit('reset', {});
    this.emitUntil(t);
    if (wasPlaying) this.play();
  }

  stop() {
    this.pause();
    this.bar?.remove();
    this.bar = null;
    this.ui = null;
    this.frames = [];
  }
}
