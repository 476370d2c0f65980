"""The bake's kernel for MODEL.md's "Putting it together" sum: the points of one call split into
chunks that fit in cache, each shaded in structure-of-arrays scratch buffers preallocated per worker
thread, with in-place ufuncs, on a ThreadPoolExecutor (numpy releases the GIL). :func:`job` holds a
call's validated inputs (``shading.shade`` checks them), :func:`run` shades them, and each chunk
goes through named steps: its inputs and view terms (:func:`_chunk_inputs`), per light the weight
of eqs. 6 and 8 (:func:`_light_weight`), the diffuse row of eqs. 1 and 5 and the specular row of
eq. 3, then the rows times the material's coefficients into the (N, 4) output.
"""

import concurrent.futures
import queue
from types import SimpleNamespace

import numpy as np

from . import model

_SIN_FLOOR = model.SIN_FLOOR
_DIST2_FLOOR = 1e-30  # floor on |eye - p|^2, |light - p|^2 so a coincident point gives v = 0, not NaN


class _Workspace:
    """Scratch buffers of one worker thread, allocated once for the largest chunk."""

    def __init__(self, dtype, size):
        self.dtype = dtype
        self.size = size
        self._bufs = {}

    def get(self, name, shape=()):
        b = self._bufs.get(name)
        if b is None:
            b = np.empty(tuple(shape) + (self.size,), dtype=self.dtype)
            self._bufs[name] = b
        return b

    def nbytes(self):
        return sum(b.nbytes for b in self._bufs.values())


def _dot(a, b, out, T):
    """out = a . b over axis 0 for SoA vectors a, b of shape (n, M) or constant columns (n, 1);
    T is an (n, M) scratch. Two constants give a filled row."""
    if a.shape[-1] == 1 and b.shape[-1] == 1:
        out.fill(float(np.sum(a * b)))
        return out
    np.multiply(a, b, out=T)
    _sum_rows(T, out)
    return out


def _sum_rows(T, out):
    """out = sum over axis 0 of T (n, M); explicit adds for small n are faster than add.reduce."""
    if T.shape[0] <= 4:
        np.add(T[0], T[1], out=out)
        for i in range(2, T.shape[0]):
            np.add(out, T[i], out=out)
    else:
        np.add.reduce(T, axis=0, out=out)
    return out


def _normalize(D, nrm2, T):
    """Normalise the per-point vectors D (n, M) in place: D /= sqrt(max(|D|^2, floor))."""
    _dot(D, D, nrm2, T)
    np.maximum(nrm2, _DIST2_FLOOR, out=nrm2)
    np.sqrt(nrm2, out=nrm2)
    np.divide(1.0, nrm2, out=nrm2)
    np.multiply(D, nrm2, out=D)


def _project(F, x, A, T):
    """A[j] = F[j] . x for each frame row j (F (m, n, M); x (n, M) or constant (n, 1))."""
    for j in range(F.shape[0]):
        _dot(F[j], x, A[j], T)


def _normal_norm2(F, x, A, out, T, T2, is_normal):
    """|x_N|^2 from the projections A = F x (eq. 1): sum_j A_j^2 for normal rows, or the squared norm
    of the explicit residual x - sum_j A_j F_j for tangent rows (never 1 - |x_T|^2); clipped to <= 1.
    T, T2 are (n, M) scratch."""
    if is_normal:
        np.multiply(A[0], A[0], out=out)
        for j in range(1, A.shape[0]):
            np.multiply(A[j], A[j], out=T[0])
            np.add(out, T[0], out=out)
    else:
        np.multiply(F[0], A[0], out=T)
        for j in range(1, F.shape[0]):
            np.multiply(F[j], A[j], out=T2)
            np.add(T, T2, out=T)
        np.subtract(x, T, out=T)
        np.multiply(T, T, out=T)
        _sum_rows(T, out)
    np.minimum(out, 1.0, out=out)
    return out


class _Job(SimpleNamespace):
    """Everything a chunk needs: validated inputs, plan, constants (built by :func:`job`)."""


def _chunk(job, ws, s, e):
    """Shade points s..e-1 into job.out[s:e] using the scratch buffers of ``ws``: the chunk's inputs
    and view terms, then one diffuse and one specular row of X per light, then X times the
    material's coefficients (:func:`_coefficients`)."""
    M = e - s
    pl = job.plan

    def buf(name, shape=()):
        return ws.get(name, shape)[..., :M]

    X = buf("X", (job.ncol,))
    X[0].fill(job.dtype.type(1))
    if pl.diffuse or pl.specular:
        c = _chunk_inputs(job, buf, s, e)
        row = 1
        for li, lconst in zip(pl.lights, job.light_cols):
            row = _light_rows(job, c, buf, X, row, li, lconst)
        # Every input in use reaches X, and NaN/inf propagate through these ufuncs (height was
        # checked above), so one reduction over X detects bad input; then name the culprit.
        if not np.isfinite(np.sum(X[1:])):
            _raise_nonfinite(job, s, e)
    o = job.out[s:e]
    np.matmul(X.T, job.coef, out=o)
    if job.clamp:
        np.minimum(o, job.dtype.type(1), out=o)
    return M


class _Chunk(SimpleNamespace):
    """One chunk's inputs in structure-of-arrays form and the terms all its lights share: the
    frame ``F``, points ``P`` (positional lights), surface normals ``NS`` (conditioning, fur), the
    view ``v`` with its projections ``B`` and ``vN2`` = |v_N|^2 (specular), the coat's
    ``log_h`` = h log(1 - rho) and ``inv_out`` = 1 / |n . v| (attenuation), scratch ``T``, ``T2``."""


def _chunk_inputs(job, buf, s, e):
    """The chunk's :class:`_Chunk`: its inputs copied into scratch rows, the view terms."""
    pl, n, m = job.plan, job.n, job.m
    c = _Chunk(T=buf("T", (n,)), T2=buf("T2", (n,)), F=buf("F", (m, n)), P=None, NS=None, v=None)
    np.copyto(c.F, job.frame[s:e].transpose(1, 2, 0))
    if pl.per_point_light:
        c.P = buf("P", (n,))
        np.copyto(c.P, job.points[s:e].T)
    if pl.condition or pl.attenuation:
        c.NS = buf("NS", (n,))
        np.copyto(c.NS, job.normal[s:e].T)
    if pl.needs_view:
        c.v = _chunk_view(job, c, buf, s, e)
    if pl.specular:
        c.B = buf("B", (m,))
        _project(c.F, c.v, c.B, c.T)
        c.vN2 = _normal_norm2(c.F, c.v, c.B, buf("vN2"), c.T, c.T2, job.frame_is_normal)
    if pl.attenuation:
        c.log_h, c.inv_out = _coat_terms(job, c, buf, s, e)
    return c


def _chunk_view(job, c, buf, s, e):
    """The direction toward the eye: the one view column, or per point normalize(eye - p)."""
    if not job.plan.per_point_view:
        return job.view
    v = buf("V", (job.n,))
    # eye - p straight from the (M, n) points: the transpose is fused into the subtraction
    np.subtract(job.eye, job.points[s:e].T if c.P is None else c.P, out=v)
    _normalize(v, buf("vnorm"), c.T)
    return v


def _coat_terms(job, c, buf, s, e):
    """Eq. 8's per-point factors: h log(1 - rho) <= 0 and 1 / max(|n . v|, floor), after checking
    the heights (finite, >= 0) in the dtype they are used in."""
    log_h = buf("H")
    height = job.height[s:e]
    if height.dtype != job.dtype:  # cast first, so the checks see the values actually used
        np.copyto(log_h, height)
        height = log_h
    hmin, hmax = np.min(height), np.max(height)
    if not (np.isfinite(hmin) and np.isfinite(hmax)):
        raise ValueError(f"height contains non-finite values (NaN or inf) near points {s}..{e - 1}")
    if hmin < 0:
        raise ValueError(f"height must be >= 0 (coat thickness above the point) near points {s}..{e - 1}")
    np.multiply(height, job.log_keep, out=log_h)
    inv_out = _dot(c.NS, c.v, buf("inv_so"), c.T)
    np.absolute(inv_out, out=inv_out)
    np.maximum(inv_out, _SIN_FLOOR, out=inv_out)
    np.divide(job.dtype.type(1), inv_out, out=inv_out)
    return log_h, inv_out


def _light_rows(job, c, buf, X, row, light, lconst):
    """Write one light's diffuse and specular rows of X from ``row`` on; return the next row."""
    pl = job.plan
    if light.positional:
        lv = buf("L", (job.n,))
        np.subtract(lconst, c.P, out=lv)
        _normalize(lv, buf("lnorm"), c.T)
    else:
        lv = lconst
    A, lN2 = buf("A", (job.m,)), buf("lN2")
    _project(c.F, lv, A, c.T)
    _normal_norm2(c.F, lv, A, lN2, c.T, c.T2, job.frame_is_normal)
    w = _light_weight(job, c, buf, lv) if pl.condition or pl.attenuation else None
    if pl.diffuse:
        _diffuse_row(job, lN2, w, X[row])
        row += 1
    if pl.specular:
        _specular_row(job, c, buf, lv, A, lN2, w, X[row])
        row += 1
    return row


def _light_weight(job, c, buf, lv):
    """The light's per-point weight: conditioning (eq. 6, clamp(n . l), or the lit side only for a
    one-sided surface, eq. 6a) times attenuation (eq. 8, exp(h log(1 - rho) (1/sin_in + 1/sin_out)))."""
    pl = job.plan
    w = buf("w")
    nl = _dot(c.NS, lv, w, c.T)
    if pl.attenuation:
        att = buf("att")
        np.absolute(nl, out=att)
        np.maximum(att, _SIN_FLOOR, out=att)
        np.divide(job.dtype.type(1), att, out=att)
        np.add(att, c.inv_out, out=att)
        np.multiply(att, c.log_h, out=att)
        np.exp(att, out=att)
    if pl.one_sided:
        np.heaviside(nl, 0.0, out=w)
    elif pl.condition:
        np.maximum(nl, 0.0, out=w)
        if pl.attenuation:
            np.multiply(w, att, out=w)
    else:
        np.copyto(w, att)
    return w


def _diffuse_row(job, lN2, w, D):
    """D = sin^p(alpha) = |l_N|^p (eqs. 1, 5) times the light's weight ``w`` (when there is one)."""
    if job.plan.compensation:
        np.log(lN2, out=D)  # lN2 = 0 -> -inf -> exp(-inf) = 0
        np.multiply(D, job.dtype.type(0.5 * job.plan.exponent), out=D)
        np.exp(D, out=D)
    else:
        np.sqrt(lN2, out=D)
    if w is not None:
        np.multiply(D, w, out=D)


def _specular_row(job, c, buf, lv, A, lN2, w, S):
    """S = clamp(|l_N||v_N| - l_T . v_T)^e (eq. 3) times the light's weight ``w`` (when there is
    one); l_T . v_T from the frame's projections A and B, or l . v - l_N . v_N for normal rows."""
    ab = c.T2[0]
    if job.m == 1:
        np.multiply(A[0], c.B[0], out=ab)
    else:
        np.multiply(A, c.B, out=c.T2[: job.m])
        ab = _sum_rows(c.T2[: job.m], buf("ab"))
    if job.frame_is_normal:
        lvdot = _dot(lv, c.v, buf("lvdot"), c.T)
        np.subtract(lvdot, ab, out=ab)
    np.multiply(lN2, c.vN2, out=S)
    np.sqrt(S, out=S)
    np.subtract(S, ab, out=S)
    np.maximum(S, 0.0, out=S)
    np.minimum(S, 1.0, out=S)
    e = job.plan.shininess
    if e == 0.0:
        S.fill(job.dtype.type(1))
    elif e != 1.0:
        np.log(S, out=S)
        np.multiply(S, job.dtype.type(e), out=S)
        np.exp(S, out=S)
    if w is not None:
        np.multiply(S, w, out=S)


def _raise_nonfinite(job, s, e):
    pl = job.plan
    checks = [("frame", job.frame)]
    if pl.per_point_view or pl.per_point_light:
        checks.append(("points", job.points))
    if pl.condition or pl.attenuation:
        checks.append(("surface_normal", job.normal))
    for name, arr in checks:
        if not np.isfinite(arr[s:e]).all():
            raise ValueError(f"{name} contains non-finite values (NaN or inf) near points {s}..{e - 1}")
    raise ValueError(f"non-finite shading values near points {s}..{e - 1} (inputs out of float range?)")


def _coefficients(material, pl, dtype):
    """Rows of the (ncol, 4) matrix taking [1, w d_1, w s_1, ...] to RGBA."""
    rows = [list(material.k_ambient * np.asarray(material.color)) + [1.0]] if pl.ambient else [[0.0, 0.0, 0.0, 1.0]]
    C = np.asarray(material.color)
    Cs = np.asarray(material.specular_color)
    for li in pl.lights:
        I = np.asarray(li.color)
        if pl.diffuse:
            rows.append(list(I * material.k_diffuse * C) + [0.0])
        if pl.specular:
            rows.append(list(I * material.k_specular * Cs) + [0.0])
    return np.asarray(rows, dtype=dtype)


def job(material, pl, pts, fr, dtype, out, *, view, eye, **inputs):
    """The :class:`_Job` of one call: inputs, the plan, the coefficients, constants as columns."""
    coef = _coefficients(material, pl, dtype)

    def col(x):
        return None if x is None else np.asarray(x, dtype=dtype)[:, None]

    return _Job(
        dtype=dtype,
        plan=pl,
        n=pts.shape[1],
        m=fr.shape[1],
        points=pts,
        frame=fr,
        view=col(view),
        eye=col(eye),
        out=out,
        coef=coef,
        ncol=coef.shape[0],
        clamp=bool(coef[:, :3].sum(axis=0).max() > 1.0 - 1e-3),
        light_cols=[col(li.position if li.positional else li.direction) for li in pl.lights],
        **inputs,
    )


def run(job, N, chunk, threads, progress):
    """Shade all N points in chunks on ``threads`` workers, each with its own scratch buffers;
    ``progress(done, N)`` from the calling thread as chunks complete."""
    starts = list(range(0, N, chunk))
    nthreads = int(min(threads, len(starts)))
    pool = queue.SimpleQueue()
    for _ in range(nthreads):
        pool.put(_Workspace(job.dtype, chunk))

    def run(s):
        ws = pool.get()
        try:
            with np.errstate(all="ignore"):
                return _chunk(job, ws, s, min(s + chunk, N))
        finally:
            pool.put(ws)

    done = 0
    if nthreads == 1:
        for s in starts:
            done += run(s)
            if progress is not None:
                progress(done, N)
        return
    with concurrent.futures.ThreadPoolExecutor(max_workers=nthreads) as ex:
        futures = [ex.submit(run, s) for s in starts]
        try:
            for f in concurrent.futures.as_completed(futures):
                done += f.result()
                if progress is not None:
                    progress(done, N)
        except BaseException:
            for f in futures:
                f.cancel()
            raise
