// 3D scene panel: the Panda from the server's URDF, the scenario's objects (board, table,
// mannequin, bowl), stain, eraser, TCP trail, target x* and the shrinking STL reach ball, and
// the tool's orientation: the measured tool frame, the frame the orientation DS tracks (a
// learned motion's q*(φ), tool down otherwise) and, along the trail, where that desired tool
// axis pointed.
// Owns the WebGL view and its pointer interactions (orbit, follow-TCP, click the board to place
// a stain, drag the robot to push it). Sends commands only through `actions`; never touches
// other panels or the socket. Z is up, as in ROS and the server's frames.

import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import URDFLoader from 'urdf-loader';
import { h, panel, notify } from '../ui.js';

const TRAIL_POINTS = 1500;
const PUSH_GAIN_N_PER_M = 300;
/** Damping of the drag spring on the TCP velocity: the teach-mode arm is lightly damped
 * (15 N·s/m) and the pushes are sampled with a delay, so the spring alone would oscillate. */
const PUSH_DAMPING_N_S_PER_M = 25;
const PUSH_MAX_N = 60;
/** In teach mode the arm is compliant: 20 N flings it about a metre (server measurement). */
const PUSH_MAX_TEACH_N = 25;
const PUSH_PERIOD_MS = 50;
/** Tool frames drawn at the TCP: the measured one and the desired one (longer, faint). */
const TOOL_AXIS_M = 0.07;
const TOOL_DESIRED_AXIS_M = 0.1;
/** Desired-orientation ticks along the trail: one per 2 cm of TCP travel, the last 400. */
const TOOL_TICKS = 400;
const TOOL_TICK_EVERY_M = 0.02;
const TOOL_TICK_M = 0.035;

export function mountScene(root, { bus, actions, robotUrdfPath, getStainRadius }) {
  const followBtn = h('button', { title: 'keep the camera on the TCP (F)' }, 'follow TCP');
  const resetBtn = h('button', { title: 'reset the camera' }, 'view');
  const trailBtn = h('button', { class: 'on', title: 'show the TCP trail' }, 'trail');
  const toolBtn = h('button', { class: 'on', title: 'show the tool frame, the orientation it tracks (faint; a learned motion\'s orientation) and, along the trail, where that tool axis pointed' }, 'tool');
  const body = panel(root, '3D scene', [followBtn, trailBtn, toolBtn, resetBtn]);
  const overlay = h('div', { class: 'overlay' }, '');
  const hint = h('div', { class: 'overlay tr' }, 'click board: place stain · drag robot: push · right-drag: pan');
  body.append(overlay, hint);

  let dirty = true; // render only when a frame, the camera or the size changed
  THREE.Object3D.DEFAULT_UP.set(0, 0, 1);
  // Software GL (headless, no GPU) pays per pixel: no MSAA and device pixels capped at 1.25.
  const renderer = new THREE.WebGLRenderer({ antialias: window.devicePixelRatio > 1, powerPreference: 'high-performance' });
  renderer.setPixelRatio(Math.min(window.devicePixelRatio, 1.25));
  renderer.setClearColor(0x0d1014);
  body.prepend(renderer.domElement);

  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(45, 1, 0.02, 50);
  camera.up.set(0, 0, 1);
  const home = { pos: new THREE.Vector3(2.0, -1.5, 1.35), target: new THREE.Vector3(0.45, 0, 0.45) };
  camera.position.copy(home.pos);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.copy(home.target);
  controls.enableDamping = false;
  controls.update();
  controls.addEventListener('change', () => (dirty = true));

  scene.add(new THREE.HemisphereLight(0xdfe8ff, 0x202428, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(2, -2, 4);
  scene.add(sun);
  const grid = new THREE.GridHelper(4, 40, 0x3a4350, 0x232a33);
  grid.rotation.x = Math.PI / 2;
  scene.add(grid);
  scene.add(new THREE.AxesHelper(0.25));

  const world = new THREE.Group(); // scenario objects, rebuilt on scenario change
  scene.add(world);
  const boards = []; // meshes a click can place a stain on

  // Dynamic markers.
  // Lambert shading: PBR costs several times more per pixel in software GL (headless, no GPU).
  const mat = (color, opts = {}) => { const { roughness, metalness, ...rest } = opts; return new THREE.MeshLambertMaterial({ color, ...rest }); };
  const target = new THREE.Mesh(new THREE.SphereGeometry(0.012, 16, 12), mat(0xf5b14c, { emissive: 0x7a4a00 }));
  target.visible = false;
  scene.add(target);
  const reachBall = new THREE.Mesh(new THREE.SphereGeometry(1, 32, 16), new THREE.MeshBasicMaterial({ color: 0xc08cff, transparent: true, opacity: 0.13, depthWrite: false }));
  const reachWire = new THREE.Mesh(new THREE.SphereGeometry(1, 16, 8), new THREE.MeshBasicMaterial({ color: 0xc08cff, wireframe: true, transparent: true, opacity: 0.35 }));
  reachBall.add(reachWire);
  reachBall.visible = false;
  scene.add(reachBall);
  const stains = new THREE.Group();
  scene.add(stains);
  const stainMat = new THREE.MeshBasicMaterial({ color: 0x6b3f1d, transparent: true, opacity: 0.85, side: THREE.DoubleSide, depthWrite: false });
  const stainMatFaint = new THREE.MeshBasicMaterial({ color: 0x8a5a33, transparent: true, opacity: 0.4, side: THREE.DoubleSide, depthWrite: false, wireframe: false });
  const stainGeom = new THREE.CircleGeometry(1, 32);
  const stainRect = new THREE.PlaneGeometry(1, 1);
  const eraser = new THREE.Mesh(new THREE.BoxGeometry(0.12, 0.05, 0.03), mat(0x2e6fd8));
  eraser.visible = false;
  scene.add(eraser);
  const tcpMarker = new THREE.Mesh(new THREE.SphereGeometry(0.008, 12, 8), new THREE.MeshBasicMaterial({ color: 0x35d0e6 }));
  scene.add(tcpMarker);
  // Tool frames: x red, y green, z (the tool axis) blue; the desired frame faint and longer.
  const toolFrame = (len, opacity) => {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.Float32BufferAttribute([0, 0, 0, len, 0, 0, 0, 0, 0, 0, len, 0, 0, 0, 0, 0, 0, len], 3));
    g.setAttribute('color', new THREE.Float32BufferAttribute([1, 0.3, 0.3, 1, 0.3, 0.3, 0.3, 1, 0.4, 0.3, 1, 0.4, 0.35, 0.6, 1, 0.35, 0.6, 1], 3));
    const l = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ vertexColors: true, transparent: opacity < 1, opacity, depthTest: false }));
    l.renderOrder = 2;
    l.visible = false;
    return l;
  };
  const toolActual = toolFrame(TOOL_AXIS_M, 1);
  const toolDesired = toolFrame(TOOL_DESIRED_AXIS_M, 0.45);
  scene.add(toolActual, toolDesired);
  // Where the desired tool axis pointed along the path: a short segment from the TCP each 2 cm.
  const { pos: tickPos, geom: tickGeom, line: toolTicks } = growingLine(THREE.LineSegments, TOOL_TICKS * 2, 0x7fb2ff, 0.7);
  scene.add(toolTicks);
  let tickLen = 0;
  let lastTick = null;
  const toolQ = new THREE.Quaternion();
  const toolZ = new THREE.Vector3();
  const pushArrow = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 0.1, 0xff5d5d, 0.04, 0.025);
  pushArrow.visible = false;
  scene.add(pushArrow);

  // Recorded demonstrations (teach panel), one coloured line each.
  const demoPaths = new THREE.Group();
  scene.add(demoPaths);
  bus.on('teach-paths', (paths) => {
    for (const c of demoPaths.children) c.geometry.dispose();
    demoPaths.clear();
    for (const d of paths ?? []) {
      const pts = (d.path_m ?? []).filter(vec3).map((q) => new THREE.Vector3(q[0], q[1], q[2]));
      if (pts.length < 2) continue;
      const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints(pts), new THREE.LineBasicMaterial({ color: d.color ?? 0xf5b14c, transparent: true, opacity: d.selected === false ? 0.35 : 0.95 }));
      line.userData.demo = d.id;
      demoPaths.add(line);
    }
    dirty = true;
  });

  const { pos: trailPos, geom: trailGeom, line: trail } = growingLine(THREE.Line, TRAIL_POINTS, 0x35d0e6, 0.75);
  scene.add(trail);
  let trailLen = 0;
  let lastTrail = null;

  // Robot from the same URDF the server loads.
  let robot = null;
  let jointNames = [];
  const loader = new URDFLoader();
  fetch(robotUrdfPath)
    .then((r) => (r.ok ? r.text() : Promise.reject(new Error(`${robotUrdfPath}: HTTP ${r.status}`))))
    .then((text) => {
      robot = loader.parse(text);
      robot.traverse((o) => {
        if (o.isMesh) {
          o.userData.robot = true;
          if (o.material) o.material = mat(o.material.color ?? 0xdddddd);
        }
      });
      // q_rad is ordered joint1..joint7; the finger joints follow (driven by the gripper width).
      const movable = Object.keys(robot.joints).filter((n) => robot.joints[n].jointType !== 'fixed');
      const armNo = (n) => Number(n.match(/joint(\d+)$/)?.[1] ?? 99);
      const arm = movable.filter((n) => !/finger/.test(n)).sort((a, b) => armNo(a) - armNo(b));
      jointNames = [...arm, ...movable.filter((n) => /finger/.test(n))];
      scene.add(robot);
      dirty = true;
      bus.emit('robot-loaded', { joints: jointNames });
      if (latest) applyFrame(latest);
    })
    .catch((err) => notify(`3D: could not load the robot URDF (${err.message})`, { key: 'urdf' }));

  // --- scenario objects -------------------------------------------------------------------
  bus.on('scenario', (sc) => {
    buildWorld(sc?.scene ?? []);
    buildSafety(sc?.safety ?? []);
  });

  // Safety sets (their CBFs are plotted): workspace boxes as wireframes, keep-out spheres
  // as translucent balls. Planes are the board surfaces already drawn.
  const safety = new THREE.Group();
  scene.add(safety);
  const safetyBtn = h('button', { class: 'on', title: 'show the safety sets' }, 'safety');
  followBtn.before(safetyBtn);
  safetyBtn.onclick = () => {
    safety.visible = !safety.visible;
    safetyBtn.classList.toggle('on', safety.visible);
    dirty = true;
  };
  function buildSafety(sets) {
    safety.clear();
    for (const st of sets) {
      if (st.kind === 'box' && vec3(st.min_m) && vec3(st.max_m)) {
        const size = st.max_m.map((v, i) => v - st.min_m[i]);
        const box = new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.BoxGeometry(...size)), new THREE.LineBasicMaterial({ color: 0x3ecf8e, transparent: true, opacity: 0.35 }));
        box.position.set(...st.min_m.map((v, i) => v + size[i] / 2));
        safety.add(box);
      } else if (st.kind === 'sphere' && vec3(st.center_m)) {
        const b = new THREE.Mesh(new THREE.SphereGeometry(st.radius_m ?? 0.1, 20, 12), new THREE.MeshBasicMaterial({ color: 0xff5d5d, transparent: true, opacity: 0.12, depthWrite: false }));
        b.position.set(...st.center_m);
        safety.add(b);
      }
    }
    dirty = true;
  }

  function buildWorld(objects) {
    dirty = true;
    world.clear();
    boards.length = 0;
    for (const ob of objects) {
      if (ob.kind === 'floor') {
        grid.position.z = ob.z;
        continue;
      }
      const m = objectMesh(ob);
      if (!m) continue;
      m.userData.object = ob;
      world.add(m);
      if (ob.kind === 'board') boards.push(m);
    }
    // Aim the home view between the robot base and the board so both are in the picture.
    const b = objects.find((o) => o.kind === 'board');
    if (b) {
      home.target.set(b.position[0] * 0.6, b.position[1] * 0.6, Math.max(0.2, b.position[2] + 0.25));
      home.pos.set(home.target.x + 1.5, home.target.y - 1.6, home.target.z + 1.1);
      camera.position.copy(home.pos);
      controls.target.copy(home.target);
      controls.update();
    }
  }

  /** Colour by what a solid is: the tool's support, an obstacle, or a named thing. */
  function solidColor(ob) {
    const n = (ob.name ?? '').toLowerCase();
    if (/bowl|water/.test(n)) return 0x5d8fb5;
    if (/mannequin|torso|leg|arm|hand|head|body|back/.test(n)) return 0xd9b89c;
    if (/table|desk/.test(n)) return 0x5b4636;
    return ob.role === 'obstacle' ? 0xb0675f : 0x6d7887;
  }

  function objectMesh(ob) {
    if (ob.kind === 'board') {
      // A thin slab; its +Z face is the writing surface a stain sits on.
      const s = ob.size;
      const g = new THREE.Group();
      const slab = new THREE.Mesh(new THREE.BoxGeometry(s[0], s[1], s[2]), mat(0xf3f5f7));
      slab.position.z = -s[2] / 2;
      const frame = new THREE.LineSegments(new THREE.EdgesGeometry(slab.geometry), new THREE.LineBasicMaterial({ color: 0x5a6676 }));
      frame.position.copy(slab.position);
      g.add(slab, frame);
      g.position.set(...ob.position);
      return g;
    }
    if (ob.kind === 'point') {
      // Named points behaviours refer to (bowl, squeeze point, home...): a small cross.
      const g = new THREE.Group();
      const m = new THREE.LineBasicMaterial({ color: 0x8591a0 });
      for (const ax of [[1, 0, 0], [0, 1, 0], [0, 0, 1]]) {
        const geo = new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(...ax).multiplyScalar(-0.015), new THREE.Vector3(...ax).multiplyScalar(0.015)]);
        g.add(new THREE.Line(geo, m));
      }
      g.position.set(...ob.position);
      return g;
    }
    if (ob.kind === 'object' || !ob.shape) return null; // the eraser / towel follows the frames
    return shapeMesh(ob.shape, mat(solidColor(ob), ob.role === 'obstacle' ? { transparent: true, opacity: 0.8 } : {}));
  }

  function shapeMesh(sh, material) {
    const c = vec3(sh.center_m) ? sh.center_m : [0, 0, 0];
    let m = null;
    switch (sh.type) {
      case 'box': {
        const he = sh.half_extents_m ?? [0.05, 0.05, 0.05];
        m = new THREE.Mesh(new THREE.BoxGeometry(2 * he[0], 2 * he[1], 2 * he[2]), material);
        m.position.set(...c);
        return m;
      }
      case 'sphere':
        m = new THREE.Mesh(new THREE.SphereGeometry(sh.radius_m ?? 0.05, 20, 14), material);
        m.position.set(...c);
        return m;
      case 'cylinder':
        material.side = THREE.DoubleSide;
        m = new THREE.Mesh(new THREE.CylinderGeometry(sh.radius_m ?? 0.05, sh.radius_m ?? 0.05, 2 * (sh.half_height_m ?? 0.05), 24, 1, true), material);
        m.rotation.x = Math.PI / 2; // three's cylinders stand on Y; ours on Z
        m.position.set(...c);
        return m;
      case 'capsule': {
        if (!vec3(sh.a_m) || !vec3(sh.b_m)) return null;
        const a = new THREE.Vector3(...sh.a_m);
        const b = new THREE.Vector3(...sh.b_m);
        const len = a.distanceTo(b);
        m = new THREE.Mesh(new THREE.CapsuleGeometry(sh.radius_m ?? 0.05, len, 6, 16), material);
        m.position.copy(a).add(b).multiplyScalar(0.5);
        if (len > 1e-9) m.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), b.clone().sub(a).normalize());
        return m;
      }
      default:
        return null; // planes are the board / table surfaces already drawn
    }
  }

  // --- frames -------------------------------------------------------------------------------
  let latest = null;
  bus.on('frame', (f) => {
    latest = f;
    dirty = true;
  });
  bus.on('reset', () => {
    trailLen = 0;
    lastTrail = null;
    trailGeom.setDrawRange(0, 0);
    tickLen = 0;
    lastTick = null;
    tickGeom.setDrawRange(0, 0);
  });

  const tcp = new THREE.Vector3();
  function applyFrame(f) {
    if (robot && Array.isArray(f.q)) {
      const n = Math.min(f.q.length, jointNames.length);
      for (let i = 0; i < n; i++) if (Number.isFinite(f.q[i])) robot.joints[jointNames[i]].setJointValue(f.q[i]);
      if (Number.isFinite(f.gripper_m)) {
        for (const jn of jointNames.slice(7)) robot.joints[jn].setJointValue(f.gripper_m / 2);
      }
    }
    if (vec3(f.tcp)) {
      tcp.set(f.tcp[0], f.tcp[1], f.tcp[2]);
      tcpMarker.position.copy(tcp);
      pushTrail(f.tcp);
    }
    placeTool(toolActual, f.tcp_quat, vec3(f.tcp));
    placeTool(toolDesired, f.tcp_quat_desired, vec3(f.tcp));
    if (vec3(f.tcp) && quat4(f.tcp_quat_desired)) pushToolTick(f.tcp, f.tcp_quat_desired);
    target.visible = vec3(f.target);
    if (target.visible) target.position.set(f.target[0], f.target[1], f.target[2]);
    const rb = f.reach;
    reachBall.visible = !!(rb && vec3(rb.center) && rb.radius_m > 0);
    if (reachBall.visible) {
      reachBall.position.set(rb.center[0], rb.center[1], rb.center[2]);
      reachBall.scale.setScalar(rb.radius_m);
    }
    syncStains(f.stains ?? []);
    const er = f.eraser;
    eraser.visible = !!(er && vec3(er.position) && !er.none);
    if (eraser.visible) eraser.position.set(er.position[0], er.position[1], er.position[2]);
    let reachText = '';
    if (reachBall.visible) {
      // Past its deadline the ball turns red (the reach is late).
      const left = Number.isFinite(rb.deadline_s) && Number.isFinite(rb.clock_s) ? rb.deadline_s - rb.clock_s : undefined;
      reachBall.material.color.setHex(left !== undefined && left < 0 ? 0xff5d5d : 0xc08cff);
      reachText = `\nreach ball r ${rb.radius_m.toFixed(3)} m${left !== undefined ? `  deadline ${left >= 0 ? `in ${left.toFixed(2)} s` : `passed ${(-left).toFixed(2)} s ago`}` : ''}`;
    }
    overlay.textContent = `t ${fmtT(f.t_s)} s   ${f.behaviour ?? '—'}   q${f.state ?? '—'}\nTCP ${vec3(f.tcp) ? f.tcp.map((v) => v.toFixed(3)).join(' ') : '—'}  |v| ${Number.isFinite(f.speed_mps) ? f.speed_mps.toFixed(3) : '—'} m/s${reachText}`;
  }

  function syncStains(list) {
    while (stains.children.length > list.length) stains.remove(stains.children[stains.children.length - 1]);
    for (let i = 0; i < list.length; i++) {
      let m = stains.children[i];
      if (!m) {
        m = new THREE.Mesh(stainGeom, stainMat);
        stains.add(m);
      }
      let s = list[i];
      if (!vec3(s.center) && lastPlaced) s = { ...lastPlaced, detected: false };
      m.visible = vec3(s.center);
      if (!m.visible) continue;
      m.position.set(s.center[0], s.center[1], s.center[2] + 0.002);
      if (Array.isArray(s.size)) {
        m.geometry = stainRect;
        m.scale.set(Math.max(0.005, s.size[0]), Math.max(0.005, s.size[1]), 1);
      } else {
        m.geometry = stainGeom;
        m.scale.setScalar(Math.max(0.005, s.radius_m ?? 0.03));
      }
      // Not yet seen by the camera: faint; being wiped: fades with the covered fraction.
      m.material = s.detected === false ? stainMatFaint : stainMat;
      m.material.opacity = s.detected === false ? 0.4 : 0.85 * (1 - 0.7 * (s.covered ?? 0));
    }
  }

  /** A tool frame at the TCP with orientation q = [w, x, y, z] (hidden without one). */
  function placeTool(frame, q, atTcp) {
    frame.visible = showTool && atTcp && quat4(q);
    if (!frame.visible) return;
    frame.position.copy(tcp);
    frame.quaternion.set(q[1], q[2], q[3], q[0]);
  }

  function pushToolTick(p, q) {
    if (lastTick && Math.hypot(p[0] - lastTick[0], p[1] - lastTick[1], p[2] - lastTick[2]) < TOOL_TICK_EVERY_M) return;
    lastTick = [p[0], p[1], p[2]];
    if (tickLen === TOOL_TICKS) {
      tickPos.copyWithin(0, 6);
      tickLen--;
    }
    toolZ.set(0, 0, TOOL_TICK_M).applyQuaternion(toolQ.set(q[1], q[2], q[3], q[0]));
    tickPos.set([p[0], p[1], p[2], p[0] + toolZ.x, p[1] + toolZ.y, p[2] + toolZ.z], tickLen * 6);
    tickLen++;
    tickGeom.setDrawRange(0, tickLen * 2);
    tickGeom.attributes.position.needsUpdate = true;
  }

  function pushTrail(p) {
    if (lastTrail && Math.hypot(p[0] - lastTrail[0], p[1] - lastTrail[1], p[2] - lastTrail[2]) < 0.002) return;
    lastTrail = [p[0], p[1], p[2]];
    if (trailLen === TRAIL_POINTS) {
      trailPos.copyWithin(0, 3);
      trailLen--;
    }
    trailPos.set(lastTrail, trailLen * 3);
    trailLen++;
    trailGeom.setDrawRange(0, trailLen);
    trailGeom.attributes.position.needsUpdate = true;
  }

  // --- interaction ----------------------------------------------------------------------------
  let follow = false;
  followBtn.onclick = () => {
    follow = !follow;
    followBtn.classList.toggle('on', follow);
  };
  trailBtn.onclick = () => {
    trail.visible = !trail.visible;
    trailBtn.classList.toggle('on', trail.visible);
  };
  let showTool = true;
  toolBtn.onclick = () => {
    showTool = !showTool;
    toolBtn.classList.toggle('on', showTool);
    toolTicks.visible = showTool;
    dirty = true;
  };
  resetBtn.onclick = () => {
    camera.position.copy(home.pos);
    controls.target.copy(home.target);
    controls.update();
  };
  window.addEventListener('keydown', (e) => {
    if (e.key === 'f' && !isTyping(e)) followBtn.click();
  });

  const ray = new THREE.Raycaster();
  const ndc = new THREE.Vector2();
  const el = renderer.domElement;
  let down = null;
  let push = null;
  let lastPlaced = null; // drawn until the camera reports the stain
  const pickAt = (ev, objs) => {
    const r = el.getBoundingClientRect();
    ndc.set(((ev.clientX - r.left) / r.width) * 2 - 1, -((ev.clientY - r.top) / r.height) * 2 + 1);
    ray.setFromCamera(ndc, camera);
    // Surfaces only: three's line threshold is 1 world unit, so the board's edge lines would
    // win every click and put the stain on the board's outline.
    return ray.intersectObjects(objs, true).find((x) => x.object.isMesh);
  };
  el.addEventListener('pointerdown', (ev) => {
    down = { x: ev.clientX, y: ev.clientY, button: ev.button };
    if (ev.button !== 0 || !robot) return;
    const hit = pickAt(ev, [robot]);
    if (!hit) return;
    // Drag on the robot: a spring from the grabbed point (which moves with the TCP) to the
    // pointer, in the plane facing the camera. In compliant teach mode the TCP follows the
    // pointer; in normal mode the impedance resists and the force stays.
    controls.enabled = false;
    const normal = camera.getWorldDirection(new THREE.Vector3()).negate();
    push = { start: hit.point.clone(), tcp0: tcp.clone(), mouse: hit.point.clone(), plane: new THREE.Plane().setFromNormalAndCoplanarPoint(normal, hit.point), force: new THREE.Vector3(), timer: null };
    push.timer = setInterval(() => sendPush(false), PUSH_PERIOD_MS);
    el.setPointerCapture(ev.pointerId);
  });
  el.addEventListener('pointermove', (ev) => {
    if (!push) return;
    pickAt(ev, []);
    const p = new THREE.Vector3();
    if (!ray.ray.intersectPlane(push.plane, p)) return;
    push.mouse.copy(p);
    updatePushForce();
  });
  /** Spring force from the grabbed point (moved with the TCP since the grab) to the pointer. */
  function updatePushForce() {
    const grab = push.start.clone().add(tcp).sub(push.tcp0);
    push.force.copy(push.mouse).sub(grab).multiplyScalar(PUSH_GAIN_N_PER_M);
    if (latest && vec3(latest.tcp_vel)) push.force.addScaledVector(new THREE.Vector3(...latest.tcp_vel), -PUSH_DAMPING_N_S_PER_M);
    const maxN = (latest?.flags ?? []).includes('teach') ? PUSH_MAX_TEACH_N : PUSH_MAX_N;
    if (push.force.length() > maxN) push.force.setLength(maxN);
    const len = push.force.length();
    pushArrow.visible = len > 0.5;
    if (pushArrow.visible) {
      pushArrow.position.copy(grab);
      pushArrow.setDirection(push.force.clone().normalize());
      pushArrow.setLength(Math.max(0.05, len / PUSH_MAX_N * 0.3), 0.04, 0.025);
    }
    overlay.textContent = `push ${len.toFixed(1)} N`;
    dirty = true;
  }
  const endPointer = (ev) => {
    const moved = down ? Math.hypot(ev.clientX - down.x, ev.clientY - down.y) : 99;
    if (push) {
      clearInterval(push.timer);
      sendPush(true);
      push = null;
      pushArrow.visible = false;
      controls.enabled = true;
    } else if (down && down.button === 0 && moved < 4 && boards.length) {
      const hit = pickAt(ev, boards);
      if (hit) {
        const r = getStainRadius();
        lastPlaced = { center: [hit.point.x, hit.point.y, hit.point.z], size: [2 * r, 2 * r] };
        actions.placeStain(lastPlaced.center, r);
      }
    }
    down = null;
  };
  el.addEventListener('pointerup', endPointer);
  el.addEventListener('pointercancel', endPointer);

  function sendPush(final) {
    if (!push) return;
    if (!final) updatePushForce(); // the TCP moved since the pointer did
    const f = final ? [0, 0, 0] : push.force.toArray();
    if (!final && push.force.length() < 0.5) return;
    actions.push(f, final ? 0 : (2 * PUSH_PERIOD_MS) / 1000); // lasts until the next one comes
  }

  // --- render loop ---------------------------------------------------------------------------
  const ro = new ResizeObserver(() => {
    const w = body.clientWidth;
    const hgt = body.clientHeight;
    if (w < 2 || hgt < 2) return;
    renderer.setSize(w, hgt, false);
    camera.aspect = w / hgt;
    camera.updateProjectionMatrix();
    dirty = true;
  });
  ro.observe(body);

  const stats = { frames: 0, since: performance.now(), fps: 0, renders: 0, pixelRatio: renderer.getPixelRatio() };
  // Adaptive resolution: software GL is fill-rate bound, so when the page drops below 30 fps
  // render fewer pixels (down to 0.55 of CSS pixels), and climb back when there is headroom.
  const maxRatio = renderer.getPixelRatio();
  function adaptResolution() {
    let r = stats.pixelRatio;
    if (stats.fps < 30 && r > 0.55) r = Math.max(0.55, r - 0.15);
    else if (stats.fps > 55 && r < maxRatio) r = Math.min(maxRatio, r + 0.1);
    if (r === stats.pixelRatio) return;
    stats.pixelRatio = r;
    renderer.setPixelRatio(r);
    renderer.setSize(body.clientWidth, body.clientHeight, false);
    dirty = true;
  }
  const prevTcp = new THREE.Vector3();
  function loop(now) {
    requestAnimationFrame(loop);
    stats.frames++;
    if (now - stats.since >= 1000) {
      stats.fps = (stats.frames * 1000) / (now - stats.since);
      stats.frames = 0;
      stats.since = now;
      adaptResolution();
    }
    if (dirty && latest) applyFrame(latest);
    if (pushArrow.visible) dirty = true;
    if (follow && robot) {
      // Move camera and target together so the view keeps its angle while tracking the TCP.
      const d = tcp.clone().sub(prevTcp);
      if (d.lengthSq() < 1) {
        camera.position.add(d);
        controls.target.add(d);
      } else controls.target.copy(tcp);
      controls.update();
    }
    prevTcp.copy(tcp);
    if (!dirty) return;
    dirty = false;
    renderer.render(scene, camera);
    stats.renders++;
  }
  requestAnimationFrame(loop);

  /** Client (page) coordinates of a world point, for tests that click the board. */
  function project(p) {
    const v = new THREE.Vector3(p[0], p[1], p[2]).project(camera);
    const r = el.getBoundingClientRect();
    return { x: r.left + ((v.x + 1) / 2) * r.width, y: r.top + ((1 - v.y) / 2) * r.height, visible: Math.abs(v.x) <= 1 && Math.abs(v.y) <= 1 && v.z < 1 };
  }

  /** What a click at client (x, y) would hit first: 'robot', 'board' or null (tests). */
  function pickKind(x, y) {
    const ev = { clientX: x, clientY: y };
    const r = robot ? pickAt(ev, [robot]) : null;
    if (r) return 'robot';
    return pickAt(ev, boards) ? 'board' : null;
  }

  /** World position of a robot link's frame (tests aim pointer drags at links). */
  function linkPosition(name) {
    const l = robot?.links?.[name];
    if (!l) return null;
    l.updateWorldMatrix(true, false);
    return new THREE.Vector3().setFromMatrixPosition(l.matrixWorld).toArray();
  }

  /** What the dynamic markers show now (tests). */
  const markers = () => ({
    stains: stains.children.filter((m) => m.visible).length,
    eraser: eraser.visible ? eraser.position.toArray() : null,
    reach: reachBall.visible ? { center: reachBall.position.toArray(), radius_m: reachBall.scale.x } : null,
    worldObjects: world.children.length,
    demoPaths: demoPaths.children.map((l) => ({ id: l.userData.demo, points: l.geometry.attributes.position.count })),
    safetySets: safety.children.length,
    // Tool frames as drawn: [w, x, y, z] (null when hidden) and the tool-axis ticks so far.
    tool: {
      actual: toolActual.visible ? [toolActual.quaternion.w, toolActual.quaternion.x, toolActual.quaternion.y, toolActual.quaternion.z] : null,
      desired: toolDesired.visible ? [toolDesired.quaternion.w, toolDesired.quaternion.x, toolDesired.quaternion.y, toolDesired.quaternion.z] : null,
      desiredAxis: toolDesired.visible ? new THREE.Vector3(0, 0, 1).applyQuaternion(toolDesired.quaternion).toArray() : null,
      ticks: tickLen,
      lastTick: tickLen > 0 ? Array.from(tickPos.subarray((tickLen - 1) * 6, tickLen * 6)) : null,
    },
  });

  /** Draw the latest frame now, not at the next animation frame, and say what is shown (tests). */
  function drawNow() {
    if (latest) applyFrame(latest);
    dirty = true;
    return markers();
  }

  return { stats, markers, drawNow, linkPosition, pickKind, get robot() { return robot; }, get jointNames() { return jointNames; }, camera, boards, renderer, project, get trailLength() { return trailLen; } };
}

/** A line (`Kind`: THREE.Line or THREE.LineSegments) over a preallocated buffer of `points`
 * vertices, drawn up to its draw range (grown by the caller). */
function growingLine(Kind, points, color, opacity) {
  const pos = new Float32Array(points * 3);
  const geom = new THREE.BufferGeometry();
  geom.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  geom.setDrawRange(0, 0);
  const line = new Kind(geom, new THREE.LineBasicMaterial({ color, transparent: true, opacity }));
  line.frustumCulled = false;
  return { pos, geom, line };
}

function vec3(v) {
  return Array.isArray(v) && v.length >= 3 && v.every((x) => Number.isFinite(x));
}
function quat4(q) {
  return Array.isArray(q) && q.length === 4 && q.every((x) => Number.isFinite(x));
}
function fmtT(t) {
  return Number.isFinite(t) ? t.toFixed(2) : '—';
}
export function isTyping(e) {
  const t = e.target;
  return t && (t.tagName === 'INPUT' || t.tagName === 'TEXTAREA' || t.tagName === 'SELECT' || t.isContentEditable || t.closest?.('.cm-editor'));
}
