// bodymark view: a self-contained landmark viewer and editor (three.js, embedded above).
// Data come from the JSON block #bm-data written by `bodymark view`; nothing is fetched.
"use strict";
window.bodymarkViewer = { ready: false };
(async function main() {
  const data = JSON.parse(document.getElementById("bm-data").textContent);
  const threeSource = document.getElementById("bm-three").textContent;
  const threeUrl = URL.createObjectURL(new Blob([threeSource], { type: "text/javascript" }));
  const THREE = await import(threeUrl);

  // ---- decoding -------------------------------------------------------------------------
  function bytes(b64) {
    const s = atob(b64);
    const out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
    return out.buffer;
  }
  const pos64 = new Float64Array(bytes(data.mesh.positions));
  const faces = new Uint32Array(bytes(data.mesh.faces));
  const fullIndex = data.mesh.full_index ? new Uint32Array(bytes(data.mesh.full_index)) : null;
  const nv = pos64.length / 3;
  const v3 = (a) => new THREE.Vector3(a[0], a[1], a[2]);
  const U = v3(data.frame.up).normalize();
  const F = v3(data.frame.front).normalize();
  const L = new THREE.Vector3().crossVectors(U, F).normalize();
  const catalog = new Map(data.catalog.map((c) => [c.name, c]));
  const mmPerUnit = data.mm_per_unit;
  const status = document.getElementById("bm-status");

  // ---- scene ----------------------------------------------------------------------------
  const host = document.getElementById("bm-view");
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  renderer.setSize(host.clientWidth, host.clientHeight);
  renderer.setClearColor(0xf4f4f6);
  host.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(30, host.clientWidth / host.clientHeight, 1e-3, 1e6);
  camera.up.copy(U);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8a90, 1.6));
  const key = new THREE.DirectionalLight(0xffffff, 1.6);
  key.position.set(0.3, 0.5, 1);
  camera.add(key);
  scene.add(camera);

  const geometry = new THREE.BufferGeometry();
  const pos32 = new Float32Array(pos64.length);
  for (let i = 0; i < pos64.length; i++) pos32[i] = pos64[i];
  geometry.setAttribute("position", new THREE.BufferAttribute(pos32, 3));
  geometry.setIndex(new THREE.BufferAttribute(faces, 1));
  geometry.computeVertexNormals();
  geometry.computeBoundingBox();
  geometry.computeBoundingSphere();
  const material = new THREE.MeshStandardMaterial({
    color: 0xc8c8ce, roughness: 0.85, metalness: 0.0, side: THREE.DoubleSide,
  });
  if (data.parts) {
    const labels = new Int8Array(bytes(data.parts.labels));
    const colors = new Float32Array(nv * 3);
    for (let v = 0; v < nv; v++) {
      const c = labels[v] >= 0 ? data.parts.colors[labels[v]] : [226, 226, 226];
      colors.set([c[0] / 255, c[1] / 255, c[2] / 255], v * 3);
    }
    geometry.setAttribute("color", new THREE.BufferAttribute(colors, 3));
    material.vertexColors = true;
    material.color.set(0xffffff);
  }
  const body = new THREE.Mesh(geometry, material);
  scene.add(body);

  // extent of the body along its own axes
  const center = new THREE.Vector3();
  let hMin = Infinity, hMax = -Infinity;
  for (let v = 0; v < nv; v++) {
    const p = new THREE.Vector3(pos64[3 * v], pos64[3 * v + 1], pos64[3 * v + 2]);
    const h = p.dot(U);
    if (h < hMin) hMin = h;
    if (h > hMax) hMax = h;
  }
  geometry.boundingBox.getCenter(center);
  const height = Math.max(hMax - hMin, 1e-9);
  const markerRadius = height * 0.0075;

  // ---- camera control: orbit (drag), pan (right drag or shift), zoom (wheel) -------------
  const target = center.clone();
  let distance = height * 2.1;
  function place(dir) {
    camera.position.copy(target).addScaledVector(dir.clone().normalize(), distance);
    camera.lookAt(target);
    changed();
  }
  const views = {
    front: () => F.clone(),
    left: () => L.clone(),
    back: () => F.clone().negate(),
    top: () => U.clone().addScaledVector(F, -0.02),
  };
  function setView(name) {
    target.copy(center);
    distance = height * 2.1;
    place(views[name]());
  }
  for (const b of document.querySelectorAll("[data-view]")) {
    b.addEventListener("click", () => setView(b.dataset.view));
  }

  // ---- landmarks ------------------------------------------------------------------------
  const sideColor = (name) => {
    const c = catalog.get(name);
    const side = c ? c.side : (/_l$/.test(name) ? "left" : /_r$/.test(name) ? "right" : "mid");
    const rgb = data.side_colors[side] || data.side_colors.mid;
    return new THREE.Color(rgb[0] / 255, rgb[1] / 255, rgb[2] / 255);
  };
  const labelsHost = document.getElementById("bm-labels");
  const file = data.landmarks ? data.landmarks : { mesh: data.name, units: data.units, landmarks: [] };
  const lms = file.landmarks.map((l) => ({ ...l, edited: !!l.edited }));
  const sphere = new THREE.SphereGeometry(1, 18, 12);
  const markers = new THREE.Group();
  scene.add(markers);
  const truthGroup = new THREE.Group();
  scene.add(truthGroup);
  const tapes = new THREE.Group();
  scene.add(tapes);
  const labelOf = new Map();
  const warnings = (file.warnings || []).map(String);

  const normals = geometry.getAttribute("normal");
  function nearestShown(p) {
    let best = 0, bd = Infinity;
    for (let v = 0; v < nv; v++) {
      const dx = pos64[3 * v] - p[0], dy = pos64[3 * v + 1] - p[1], dz = pos64[3 * v + 2] - p[2];
      const d = dx * dx + dy * dy + dz * dz;
      if (d < bd) { bd = d; best = v; }
    }
    return best;
  }
  function normalAt(v) { return new THREE.Vector3(normals.getX(v), normals.getY(v), normals.getZ(v)); }
  function markerScale(l) {
    const c = typeof l.confidence === "number" ? Math.max(0, Math.min(1, l.confidence)) : 1;
    return markerRadius * (0.55 + 0.9 * c);
  }
  function makeLabel(text, cls, name) {
    const d = document.createElement("div");
    d.className = "bm-label " + cls;
    d.textContent = text;
    if (name) d.dataset.name = name;
    labelsHost.appendChild(d);
    return d;
  }
  function addMarker(l) {
    const m = new THREE.Mesh(sphere, new THREE.MeshStandardMaterial({
      color: sideColor(l.name), roughness: 0.5, emissive: sideColor(l.name), emissiveIntensity: 0.25,
    }));
    m.position.set(l.position[0], l.position[1], l.position[2]);
    m.scale.setScalar(markerScale(l));
    m.userData.lm = l;
    // the display vertex of the landmark: its own vertex when the mesh is shown whole
    l.shown = !fullIndex && Number.isInteger(l.vertex) && l.vertex < nv ? l.vertex : nearestShown(l.position);
    markers.add(m);
    l.marker = m;
    l.label = makeLabel(l.name, "bm-lm", l.name);
    labelOf.set(l.name, l.label);
  }
  lms.forEach(addMarker);

  // ground truth and errors
  const truth = new Map();
  if (data.truth) {
    document.getElementById("bm-truth-toggle").hidden = false;
    const tgeom = new THREE.OctahedronGeometry(1);
    for (const t of data.truth.landmarks) {
      truth.set(t.name, t);
      const m = new THREE.Mesh(tgeom, new THREE.MeshStandardMaterial({ color: 0x333338 }));
      m.position.set(t.position[0], t.position[1], t.position[2]);
      m.scale.setScalar(markerRadius * 0.8);
      truthGroup.add(m);
      t.label = makeLabel("", "bm-truth", "truth:" + t.name);
      t.marker = m;
      t.shown = nearestShown(t.position);
    }
  }
  const errorLines = new THREE.Group();
  truthGroup.add(errorLines);
  function errorOf(l) {
    const t = truth.get(l.name);
    if (!t) return null;
    const d = v3(l.position).distanceTo(v3(t.position));
    return mmPerUnit ? d * mmPerUnit : d;
  }
  function refreshTruth() {
    errorLines.clear();
    for (const t of truth.values()) {
      const l = lms.find((x) => x.name === t.name);
      t.label.textContent = l ? "" : `${t.name} (missed)`;
      t.missed = !l;
      if (!l) continue;
      l.label.textContent = `${l.name} ${errorOf(l).toFixed(1)}${mmPerUnit ? " mm" : ""}`;
      const g = new THREE.BufferGeometry().setFromPoints([v3(l.position), v3(t.position)]);
      errorLines.add(new THREE.Line(g, new THREE.LineBasicMaterial({ color: 0xd02020 })));
    }
  }
  refreshTruth();

  // measurements: tapes and rulers
  if (data.measurements && data.measurements.length) {
    document.getElementById("bm-tapes-toggle").hidden = false;
    for (const m of data.measurements) {
      if (!m.path || m.path.length < 2) continue;
      const pts = m.path.map(v3);
      const g = new THREE.BufferGeometry().setFromPoints(pts);
      const line = m.closed ? new THREE.LineLoop(g, new THREE.LineBasicMaterial({ color: 0x1478c8 }))
        : new THREE.Line(g, new THREE.LineBasicMaterial({ color: 0xe08214 }));
      tapes.add(line);
      let at = pts[pts.length - 1];
      if (m.closed) for (const p of pts) if (p.dot(L) > at.dot(L)) at = p;
      line.userData.anchor = at;
      line.userData.label = makeLabel(`${m.name} ${m.value.toFixed(m.unit === "mm" ? 0 : 2)} ${m.unit}`, "bm-tape");
    }
  }

  // ---- labels follow the markers --------------------------------------------------------
  const showLabels = document.getElementById("bm-show-labels");
  const showTruth = document.getElementById("bm-show-truth");
  const showTapes = document.getElementById("bm-show-tapes");
  function project(p) {
    const q = p.clone().project(camera);
    const r = renderer.domElement.getBoundingClientRect();
    return { x: r.left + (q.x + 1) / 2 * r.width, y: r.top + (1 - q.y) / 2 * r.height, z: q.z };
  }
  function placeLabel(el, p, visible, shownVertex) {
    const s = project(p);
    const on = visible && s.z < 1 && s.z > -1;
    el.classList.toggle("bm-hidden", !on);
    if (on) { el.style.left = s.x + "px"; el.style.top = s.y + "px"; }
    if (on && shownVertex !== undefined) {
      // a landmark on a surface that faces away from the camera: its label is dimmed
      const toCamera = camera.position.clone().sub(p);
      el.classList.toggle("bm-back", normalAt(shownVertex).dot(toCamera) < 0);
    }
  }
  function updateLabels() {
    for (const l of lms) placeLabel(l.label, l.marker.position, showLabels.checked, l.shown);
    for (const t of truth.values()) placeLabel(t.label, t.marker.position, showTruth.checked && showLabels.checked && t.missed, t.shown);
    for (const line of tapes.children) placeLabel(line.userData.label, line.userData.anchor, showTapes.checked);
    truthGroup.visible = showTruth.checked;
    tapes.visible = !showTapes || showTapes.checked;
  }
  for (const c of [showLabels, showTruth, showTapes]) c.addEventListener("change", changed);

  // ---- info panel -----------------------------------------------------------------------
  const info = document.getElementById("bm-info");
  let selected = null;
  function fmt(x) { return typeof x === "number" ? x.toPrecision(6) : String(x); }
  function showInfo(l) {
    if (!l) { info.hidden = true; return; }
    const c = catalog.get(l.name);
    const err = errorOf(l);
    const ws = warnings.filter((w) => w.includes(l.name));
    info.hidden = false;
    info.innerHTML = "";
    const h = document.createElement("h3");
    h.textContent = l.name + (l.edited ? " (edited)" : "");
    info.appendChild(h);
    const rows = [
      ["definition", c ? c.definition : "not in the catalog"],
      ["confidence", typeof l.confidence === "number" ? l.confidence.toFixed(2) : "—"],
      ["vertex", l.vertex ?? "—"],
      ["position", l.position.map(fmt).join(", ") + " " + (data.units || "")],
    ];
    if (err !== null) rows.push(["error", err.toFixed(1) + (mmPerUnit ? " mm" : " units") + " to the truth"]);
    for (const [k, v] of rows) {
      const p = document.createElement("div");
      p.className = k === "definition" ? "bm-def" : "";
      p.textContent = k === "definition" ? v : `${k}: ${v}`;
      info.appendChild(p);
    }
    for (const w of ws) {
      const p = document.createElement("div");
      p.className = "bm-warn";
      p.textContent = "warning: " + w;
      info.appendChild(p);
    }
  }
  function select(l) {
    if (selected) selected.label.classList.remove("bm-selected");
    selected = l;
    if (l) l.label.classList.add("bm-selected");
    document.getElementById("bm-delete").disabled = !l;
    showInfo(l);
  }

  // ---- summary --------------------------------------------------------------------------
  const summary = document.getElementById("bm-summary");
  function refreshSummary() {
    const lines = [];
    const edited = lms.filter((l) => l.edited).length;
    lines.push(`<div>${data.name}: ${data.mesh.full_vertices} vertices` +
      (data.mesh.decimated ? ` (shown with ${nv})` : "") + `, ${data.units}</div>`);
    lines.push(`<div>${lms.length} landmarks${edited ? `, ${edited} edited` : ""}` +
      (file.method ? ` — ${file.method}` : "") + "</div>");
    if (truth.size) {
      const errs = lms.map((l) => [l.name, errorOf(l)]).filter((e) => e[1] !== null).sort((a, b) => b[1] - a[1]);
      const mean = errs.reduce((s, e) => s + e[1], 0) / Math.max(errs.length, 1);
      lines.push(`<div>mean error to the truth ${mean.toFixed(1)}${mmPerUnit ? " mm" : ""} over ${errs.length}; worst:</div><table>` +
        errs.slice(0, 8).map((e) => `<tr><td>${e[0]}</td><td>${e[1].toFixed(1)}</td></tr>`).join("") + "</table>");
    }
    for (const w of warnings) lines.push(`<div class="bm-warn">warning: ${w.replace(/</g, "&lt;")}</div>`);
    summary.innerHTML = lines.join("");
  }
  refreshSummary();

  // ---- picking and editing --------------------------------------------------------------
  const raycaster = new THREE.Raycaster();
  function rayAt(ev) {
    const r = renderer.domElement.getBoundingClientRect();
    const ndc = new THREE.Vector2(((ev.clientX - r.left) / r.width) * 2 - 1, -((ev.clientY - r.top) / r.height) * 2 + 1);
    raycaster.setFromCamera(ndc, camera);
    return raycaster;
  }
  function markerAt(ev) {
    const hits = rayAt(ev).intersectObjects(markers.children, false);
    return hits.length ? hits[0].object.userData.lm : null;
  }
  // A surface point under the pointer: position and vertex on the full mesh.
  function surfaceAt(ev) {
    const hits = rayAt(ev).intersectObject(body, false);
    if (!hits.length) return null;
    const h = hits[0];
    const corners = [h.face.a, h.face.b, h.face.c];
    let best = corners[0], bd = Infinity;
    for (const c of corners) {
      const d = h.point.distanceToSquared(new THREE.Vector3(pos64[3 * c], pos64[3 * c + 1], pos64[3 * c + 2]));
      if (d < bd) { bd = d; best = c; }
    }
    const vertex = fullIndex ? fullIndex[best] : best;
    // On a decimated display mesh the full surface is known at the kept vertices only.
    const position = fullIndex ? [pos64[3 * best], pos64[3 * best + 1], pos64[3 * best + 2]]
      : [h.point.x, h.point.y, h.point.z];
    return { position, vertex, shown: best };
  }
  function moveTo(l, s) {
    l.position = s.position;
    l.vertex = s.vertex;
    l.edited = true;
    l.marker.position.set(s.position[0], s.position[1], s.position[2]);
    l.shown = s.shown;
    refreshTruth();
    refreshSummary();
    showInfo(l);
    changed();
  }

  const addSelect = document.getElementById("bm-add-name");
  function refreshAddList() {
    const have = new Set(lms.map((l) => l.name));
    addSelect.innerHTML = "";
    for (const c of data.catalog) {
      if (have.has(c.name)) continue;
      const o = document.createElement("option");
      o.value = o.textContent = c.name;
      addSelect.appendChild(o);
    }
    document.getElementById("bm-add").disabled = !addSelect.options.length;
  }
  refreshAddList();
  let placing = null;
  const addButton = document.getElementById("bm-add");
  addButton.addEventListener("click", () => {
    placing = placing ? null : addSelect.value;
    addButton.classList.toggle("bm-active", !!placing);
    status.textContent = placing ? `click the surface where ${placing} goes` : "";
  });
  // ---- undo: a snapshot of the landmarks before each edit --------------------------------
  const history = [];
  const undoButton = document.getElementById("bm-undo");
  function snapshot() {
    history.push({
      lms: lms.map((l) => ({ name: l.name, position: l.position.slice(), vertex: l.vertex,
        confidence: l.confidence, edited: l.edited })),
      deleted: deleted.slice(),
    });
    undoButton.disabled = false;
  }
  function undo() {
    const h = history.pop();
    undoButton.disabled = !history.length;
    if (!h) return;
    select(null);
    for (const l of lms) { markers.remove(l.marker); l.label.remove(); }
    lms.length = 0;
    for (const r of h.lms) { lms.push(r); addMarker(r); }
    deleted.length = 0;
    deleted.push(...h.deleted);
    refreshTruth();
    refreshSummary();
    refreshAddList();
    status.textContent = "undone";
    changed();
  }
  undoButton.addEventListener("click", undo);
  function deleteSelected() {
    if (!selected) return;
    snapshot();
    const l = selected;
    select(null);
    markers.remove(l.marker);
    l.label.remove();
    lms.splice(lms.indexOf(l), 1);
    deleted.push(l.name);
    refreshTruth();
    refreshSummary();
    refreshAddList();
    changed();
  }
  const deleted = [];
  document.getElementById("bm-delete").addEventListener("click", deleteSelected);
  window.addEventListener("keydown", (e) => {
    if (e.key === "Delete" || e.key === "Backspace") deleteSelected();
    if ((e.ctrlKey || e.metaKey) && e.key.toLowerCase() === "z") { e.preventDefault(); undo(); }
    if (e.key >= "1" && e.key <= "4") setView(["front", "left", "back", "top"][+e.key - 1]);
  });

  let drag = null;
  const el = renderer.domElement;
  el.addEventListener("contextmenu", (e) => e.preventDefault());
  el.addEventListener("pointerdown", (ev) => {
    el.setPointerCapture(ev.pointerId);
    if (placing && ev.button === 0) {
      const s = surfaceAt(ev);
      if (s) {
        snapshot();
        const l = { name: placing, position: s.position, vertex: s.vertex, edited: true };
        lms.push(l);
        addMarker(l);
        placing = null;
        addButton.classList.remove("bm-active");
        status.textContent = `added ${l.name}`;
        refreshAddList();
        refreshTruth();
        refreshSummary();
        select(l);
        changed();
      }
      return;
    }
    const hit = ev.button === 0 ? markerAt(ev) : null;
    if (hit) {
      select(hit);
      drag = { kind: "landmark", lm: hit, moved: false };
    } else {
      drag = { kind: ev.button === 2 || ev.shiftKey ? "pan" : "orbit", x: ev.clientX, y: ev.clientY, moved: false };
    }
  });
  el.addEventListener("pointermove", (ev) => {
    if (!drag) {
      const h = markerAt(ev);
      el.style.cursor = h ? "grab" : placing ? "crosshair" : "default";
      if (h && !selected) showInfo(h);
      return;
    }
    if (drag.kind === "landmark") {
      const s = surfaceAt(ev);
      if (s) {
        if (!drag.moved) snapshot();
        moveTo(drag.lm, s);
        drag.moved = true;
      }
      return;
    }
    const dx = ev.clientX - drag.x, dy = ev.clientY - drag.y;
    drag.x = ev.clientX; drag.y = ev.clientY;
    if (Math.abs(dx) + Math.abs(dy) > 0) drag.moved = true;
    const offset = camera.position.clone().sub(target);
    if (drag.kind === "orbit") {
      offset.applyAxisAngle(U, -dx * 0.008);
      const right = new THREE.Vector3().crossVectors(offset, U).normalize();
      const turned = offset.clone().applyAxisAngle(right, dy * 0.008);
      const angle = turned.angleTo(U);
      if (angle > 0.03 && angle < Math.PI - 0.03) offset.copy(turned);
      camera.position.copy(target).add(offset);
      camera.lookAt(target);
    } else {
      const k = distance * 0.0015;
      const right = new THREE.Vector3().setFromMatrixColumn(camera.matrix, 0);
      const up = new THREE.Vector3().setFromMatrixColumn(camera.matrix, 1);
      const move = right.multiplyScalar(-dx * k).addScaledVector(up, dy * k);
      target.add(move);
      camera.position.add(move);
    }
    changed();
  });
  el.addEventListener("pointerup", (ev) => {
    if (drag && drag.kind !== "landmark" && !drag.moved && ev.button === 0) select(markerAt(ev));
    if (drag && drag.kind === "landmark" && drag.moved) status.textContent = `moved ${drag.lm.name}`;
    drag = null;
  });
  el.addEventListener("wheel", (ev) => {
    ev.preventDefault();
    distance *= Math.exp(ev.deltaY * 0.001);
    const dir = camera.position.clone().sub(target).normalize();
    place(dir);
  }, { passive: false });

  // ---- saving ---------------------------------------------------------------------------
  function document_() {
    const out = JSON.parse(JSON.stringify(file, (k, v) => (k === "marker" || k === "label" ? undefined : v)));
    out.landmarks = lms.map((l) => {
      const r = { name: l.name, position: l.position.slice() };
      if (l.vertex !== undefined && l.vertex !== null) r.vertex = l.vertex;
      if (typeof l.confidence === "number" && !l.edited) r.confidence = l.confidence;
      r.edited = !!l.edited;
      return r;
    });
    out.edited_with = `bodymark view ${data.version}`;
    if (deleted.length) out.deleted = deleted.slice();
    return out;
  }
  document.getElementById("bm-save").addEventListener("click", () => {
    const text = JSON.stringify(document_(), null, 2) + "\n";
    const a = document.createElement("a");
    a.href = URL.createObjectURL(new Blob([text], { type: "application/json" }));
    a.download = `${data.stem}.landmarks.json`;
    document.body.appendChild(a);
    a.click();
    a.remove();
    status.textContent = `saved ${a.download}`;
  });

  // ---- render loop ----------------------------------------------------------------------
  let dirty = true;
  function changed() { dirty = true; }
  window.addEventListener("resize", () => {
    camera.aspect = host.clientWidth / host.clientHeight;
    camera.updateProjectionMatrix();
    renderer.setSize(host.clientWidth, host.clientHeight);
    changed();
  });
  function frame() {
    if (dirty) {
      dirty = false;
      camera.updateMatrixWorld();
      renderer.render(scene, camera);
      updateLabels();
    }
    requestAnimationFrame(frame);
  }
  setView("front");
  frame();
  Object.assign(window.bodymarkViewer, {
    ready: true,
    landmarks: () => lms.map((l) => ({ name: l.name, position: l.position.slice(), vertex: l.vertex, edited: l.edited })),
    screenOf: (name) => { const l = lms.find((x) => x.name === name); return l ? project(l.marker.position) : null; },
    document: document_,
    setView,
    undo,
  });
})().catch((e) => {
  const s = document.getElementById("bm-status");
  if (s) s.textContent = "error: " + e;
  window.bodymarkViewer.error = String(e);
  throw e;
});
