// Bounding spheres as (cx, cy, cz, r) in flat arrays, a negative radius meaning empty:
// growing one to hold another, for the hierarchy's nodes and the edge keys' spheres.

/** Grow sphere `a` (at a[ia..ia+4)) to the smallest sphere holding it and sphere `b`. */
export function encloseSphere(a: Float64Array, ia: number, b: ArrayLike<number>, ib: number): void {
  const rb = b[ib + 3];
  if (rb < 0) return;
  const ra = a[ia + 3];
  if (ra < 0) {
    for (let c = 0; c < 4; c++) a[ia + c] = b[ib + c];
    return;
  }
  const dx = b[ib] - a[ia], dy = b[ib + 1] - a[ia + 1], dz = b[ib + 2] - a[ia + 2];
  const d = Math.sqrt(dx * dx + dy * dy + dz * dz);
  if (d + rb <= ra) return;
  if (d + ra <= rb) {
    for (let c = 0; c < 4; c++) a[ia + c] = b[ib + c];
    return;
  }
  const r = (d + ra + rb) / 2, t = (r - ra) / d;
  a[ia] += t * dx;
  a[ia + 1] += t * dy;
  a[ia + 2] += t * dz;
  a[ia + 3] = r;
}

/** Nearest depth of sphere i along the unit view direction `forward` from `eye`, at least `near`. */
export function nearestDepth(s: ArrayLike<number>, i: number, ex: number, ey: number, ez: number,
  fx: number, fy: number, fz: number, near: number): number {
  const depth = (s[i] - ex) * fx + (s[i + 1] - ey) * fy + (s[i + 2] - ez) * fz - s[i + 3];
  return depth > near ? depth : near;
}
