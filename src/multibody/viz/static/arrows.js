// multibody: the contact forces drawn as arrows, for the pages of scenes with
// Scene.contact_forces (viz/contact_arrows.py): only those pages carry it.
/* eslint-disable no-var */
var multibodyArrows = (function () {
  'use strict';
  const THREE = globalThis.THREE;

  // Contact forces as arrows (viz/contact_arrows.py): a compliant contact's force from the
  // poses' values (point, force); an impact's impulse for a moment after it, and its force
  // while it rests, from what the contacts did (the motion's rows: event, t, contact, impulse).
  function makeArrows(spec, world) {
    const arrows = spec.specs.map((a) => {
      const helper = new THREE.ArrowHelper(new THREE.Vector3(0, 0, 1), new THREE.Vector3(), 1, a.color);
      helper.name = `force:${a.name}`;
      helper.visible = false;
      world.add(helper);
      return { ...a, helper, origin: [0, 0, 0], vector: [0, 0, 0] };
    });
    let forceScale = spec.scale || 1, impulseScale = spec.scale || 1, rows = spec.rows, window_ = 0;
    const last = (name, t) => {           // the contact's last impact at or before t, and if it rests
      let impact = null, resting = false;
      for (const row of rows) {
        if (row.contact !== name || row.t > t) continue;
        if (row.event === 'impact') impact = row;
        if (row.event === 'rest') { resting = true; impact = row; }
        if (row.event === 'release') resting = false;
      }
      return { impact, resting };
    };
    const along = (v, o, length) => [v[o] * length, v[o + 1] * length, v[o + 2] * length];
    function vectorOf(a, out, t) {        // the arrow's vector in newtons (or N s), unscaled
      const o = a.offset;
      if (a.kind === 'force') return { v: [out[o + 3], out[o + 4], out[o + 5]], scale: forceScale };
      const { impact, resting } = last(a.name, t);
      if (resting) return { v: along(out, o + 3, out[o + 6]), scale: forceScale };
      if (impact && t - impact.t <= window_) return { v: along(out, o + 3, impact.impulse), scale: impulseScale };
      return { v: [0, 0, 0], scale: 0 };
    }
    return {
      // The motion's rows, and (for automatic scales) the largest force and impulse along it.
      rescale(motionRows, times, valuesAt, size, t0, t1) {
        rows = motionRows || [];
        window_ = 0.03 * (t1 - t0);
        if (spec.scale) return;
        let force = 0, impulse = 0;
        for (const row of rows) if (row.event === 'impact') impulse = Math.max(impulse, Math.abs(row.impulse));
        for (const t of times) {
          const out = valuesAt(t);
          for (const a of arrows) {
            const o = a.offset;
            if (a.kind === 'force') force = Math.max(force, Math.hypot(out[o + 3], out[o + 4], out[o + 5]));
            else if (last(a.name, t).resting) force = Math.max(force, Math.abs(out[o + 6]));
          }
        }
        const length = 0.25 * size;
        forceScale = force > 0 ? length / force : 1;
        impulseScale = impulse > 0 ? length / impulse : 1;
      },
      update(out, t) {
        for (const a of arrows) {
          const o = a.offset, { v, scale } = vectorOf(a, out, t);
          const length = Math.hypot(v[0], v[1], v[2]) * scale;
          a.origin = [out[o], out[o + 1], out[o + 2]];
          a.vector = v.map((c) => c * scale);
          a.helper.visible = length > 0 && Number.isFinite(length);
          if (!a.helper.visible) continue;
          a.helper.position.set(...a.origin);
          a.helper.setDirection(new THREE.Vector3(...v).normalize());
          a.helper.setLength(length, 0.25 * length, 0.1 * length);
        }
      },
      // What is drawn: per arrow its name, kind, visibility, origin and vector (scene frame).
      state: () => arrows.map((a) => ({ name: a.name, kind: a.kind, visible: a.helper.visible,
        origin: a.origin.slice(), vector: a.vector.slice() })),
    };
  }

  return { makeArrows };
})();
