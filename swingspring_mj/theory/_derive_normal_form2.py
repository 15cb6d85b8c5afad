"""Sympy derivation of the second-order normal form of the swinging spring.

Run ``python -m swingspring_mj.theory._derive_normal_form2`` to regenerate
``swingspring_mj/theory/_normal_form2_coefficients.py`` (``--check`` only compares).

The derivation, step by step (all per unit mass: the mass only scales the Hamiltonian)
----------------------------------------------------------------------------------------
1. Hamiltonian of the point mass in paper coordinates (origin at the equilibrium, z up, pivot at
   ``z = l``), Cartesian momenta ``p = v``::

       H = |p|^2 / 2 + omega_Z^2 (r - l0)^2 / 2 + g z,   r = sqrt(x^2 + y^2 + (l - z)^2),

   with ``g = omega_R^2 l`` and ``l0 = l (1 - omega_R^2 / omega_Z^2)``. The potential is expanded
   to fourth order in ``(x, y, z)``: ``H = H2 + H3 + H4 + O(5)``. (On the axis ``r = l - z`` and
   the potential is exactly quadratic in ``z``: no ``z^3``, ``z^4`` terms.)
2. Complex amplitudes (metres) with the envelope convention of the project::

       a = x - i p_x / omega_R,  b = y - i p_y / omega_R,
       c = sqrt(omega_Z / (2 omega_R)) (z - i p_z / omega_Z),

   so ``x = Re a``, ``z = sqrt(2 omega_R / omega_Z) Re c`` and at the paper's resonance
   ``c = z - i p_z / (2 omega_R)``. Poisson brackets ``{a, a*} = {b, b*} = 2i/omega_R``,
   ``{c, c*} = i/omega_R``; ``H2 = omega_R^2 (|a|^2 + |b|^2)/2 + omega_R omega_Z |c|^2`` and
   ``N = |a|^2 + |b|^2 + 4|c|^2`` generates the resonant rotation (frequencies
   ``omega_R, omega_R, 2 omega_R``). A monomial ``M`` turns under ``H2`` at the true frequency
   ``Omega_M = omega_R (n_a + n_b) + omega_Z n_c`` (``n`` = power minus conjugate power):
   ``{M, H2} = i Omega_M M``. It is *resonant* when ``n_a + n_b + 2 n_c = 0``.
3. Lie transform (Deprit), physical = time-1 flow of the generator ``W`` applied to the
   normal-form variables, ``K = exp(ad_W) H`` with ``ad_W f = {f, W}``::

       K3 = H3 + {H2, W3}                                   -> W3 = sum_M h_M M / (i Omega_M)
       K4 = H4 + {H3, W3} + {{H2, W3}, W3} / 2                (non-resonant M of H3)

   and the normal form keeps the resonant parts ``K3 = res(H3)``, ``K4 = res(K4)``. The true
   frequencies are used in the divisors (``omega_Z`` exactly), so the detuning
   ``sigma = omega_Z - 2 omega_R`` stays in ``H2`` and the resonant monomials (whose divisor
   would be ``sigma``) are not removed. ``{H3, W3}`` contains the zero-frequency products of the
   cubic terms: the mean stretch ``z ~ (x^2 + y^2)`` and the second harmonics they drive.
4. In three-wave variables ``A = (a + i b)/2``, ``B = (a - i b)/2``, ``C = c`` (brackets
   ``{A, A*} = {B, B*} = {C, C*} = i/omega_R``) the axial and resonant symmetries leave::

       K3 = k3 (A B C* + A* B* C),
       K4 = d_AA (|A|^4 + |B|^4) + d_AB |A|^2 |B|^2 + d_AC (|A|^2 + |B|^2) |C|^2 + d_CC |C|^4,

   which the script checks (it fails if any other quartic monomial survives).
5. The near-identity map to first order in ``W3``: physical ``zeta = zeta' + {zeta', W3}``,
   normal ``zeta' = zeta - {zeta, W3}``, with ``{a, W} = (2i/omega_R) dW/da*``,
   ``{c, W} = (i/omega_R) dW/dc*``. The generated module lists the monomials of ``W3``.

Coefficients are written as exact sympy expressions in ``omega_R, omega_Z, l`` (computed from
``m, l, g, k`` by the generated functions) turned into Python code with ``sympy.pycode``.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

import sympy as sp

__all__ = ["derive", "main", "render_module"]

wR, wZ, L = sp.symbols("omega_R omega_Z l", positive=True)
a, ac, b, bc, c, cc = sp.symbols("a a_c b b_c c c_c")  # a_c stands for conj(a), ...
VARS = (a, ac, b, bc, c, cc)
# nu_j of the bracket {zeta_j, zeta_j*} = 2 i / nu_j (resonant frequencies of a, b, c)
NU = (wR, wR, 2 * wR)

OUT = Path(__file__).with_name("_normal_form2_coefficients.py")


def potential_series(order: int = 4) -> tuple[sp.Expr, ...]:
    """The potential per unit mass expanded in ``(x, y, z)``: terms of degree 2 .. ``order``."""
    x, y, z, eps = sp.symbols("x y z epsilon")
    g = wR**2 * L
    l0 = L * (1 - wR**2 / wZ**2)
    r = sp.sqrt((eps * x) ** 2 + (eps * y) ** 2 + (L - eps * z) ** 2)
    V = wZ**2 * (r - l0) ** 2 / 2 + g * eps * z
    ser = sp.series(V, eps, 0, order + 1).removeO()
    terms = []
    for n in range(order + 1):
        terms.append(sp.simplify(sp.expand(ser.coeff(eps, n))))
    assert sp.simplify(terms[1]) == 0, "the origin must be the equilibrium"
    return tuple(terms), (x, y, z)


def bracket(f: sp.Expr, g: sp.Expr) -> sp.Expr:
    """``{f, g} = sum_j (2 i / nu_j)(df/dzeta_j dg/dzeta_j* - df/dzeta_j* dg/dzeta_j)``."""
    out = 0
    for j in range(3):
        z, zc = VARS[2 * j], VARS[2 * j + 1]
        out += 2 * sp.I / NU[j] * (sp.diff(f, z) * sp.diff(g, zc) - sp.diff(f, zc) * sp.diff(g, z))
    return sp.expand(out)


def monomials(expr: sp.Expr) -> dict[tuple[int, ...], sp.Expr]:
    poly = sp.Poly(sp.expand(expr), *VARS)
    return {m: sp.simplify(cf) for m, cf in poly.terms() if sp.simplify(cf) != 0}


def charges(m: tuple[int, ...]) -> tuple[int, int, int]:
    return m[0] - m[1], m[2] - m[3], m[4] - m[5]


def is_resonant(m: tuple[int, ...]) -> bool:
    na, nb, nc = charges(m)
    return na + nb + 2 * nc == 0


def true_frequency(m: tuple[int, ...]) -> sp.Expr:
    na, nb, nc = charges(m)
    return wR * (na + nb) + wZ * nc


def mono(m: tuple[int, ...]) -> sp.Expr:
    return sp.Mul(*[v**e for v, e in zip(VARS, m, strict=True)])


def derive() -> dict:
    """The whole derivation; returns the coefficients (sympy) and the monomials of ``W3``."""
    (V0, _V1, V2, V3, V4), (x, y, z) = potential_series(4)
    sub = {
        x: (a + ac) / 2,
        y: (b + bc) / 2,
        z: sp.sqrt(2 * wR / wZ) * (c + cc) / 2,
    }
    # kinetic part: p_x = i omega_R (a - a*) / 2, p_z = i sqrt(2 omega_R omega_Z) (c - c*) / 2
    px = sp.I * wR * (a - ac) / 2
    py = sp.I * wR * (b - bc) / 2
    pz = sp.I * sp.sqrt(2 * wR * wZ) * (c - cc) / 2
    H2 = sp.expand((px**2 + py**2 + pz**2) / 2 + V2.subs(sub))
    H2_expected = sp.expand(wR**2 * (a * ac + b * bc) / 2 + wR * wZ * c * cc)
    assert sp.simplify(H2 - H2_expected) == 0, H2
    H3 = sp.expand(V3.subs(sub))
    H4 = sp.expand(V4.subs(sub))

    # the bracket reproduces the H2 flow: {M, H2} = i Omega_M M
    for m in monomials(H3):
        lhs = bracket(mono(m), H2)
        assert sp.simplify(lhs - sp.I * true_frequency(m) * mono(m)) == 0

    W3 = 0
    K3 = 0
    for m, h in monomials(H3).items():
        if is_resonant(m):
            K3 += h * mono(m)
        else:
            W3 += h / (sp.I * true_frequency(m)) * mono(m)
    W3 = sp.expand(W3)
    K3 = sp.expand(K3)
    # homological equation: K3 = H3 + {H2, W3}
    assert sp.simplify(sp.expand(H3 + bracket(H2, W3) - K3)) == 0

    K4_full = sp.expand(H4 + bracket(H3, W3) + bracket(bracket(H2, W3), W3) / 2)
    K4 = 0
    for m, h in monomials(K4_full).items():
        if is_resonant(m):
            K4 += h * mono(m)
    K4 = sp.expand(K4)

    # three-wave form: a = A + B, b = -i (A - B), C = c
    A, Ac, B, Bc, C, Cc = sp.symbols("A A_c B B_c C C_c")
    tw = {a: A + B, ac: Ac + Bc, b: -sp.I * (A - B), bc: sp.I * (Ac - Bc), c: C, cc: Cc}
    K3_tw = sp.Poly(sp.expand(K3.subs(tw, simultaneous=True)), A, Ac, B, Bc, C, Cc)
    K4_tw = sp.Poly(sp.expand(K4.subs(tw, simultaneous=True)), A, Ac, B, Bc, C, Cc)
    k3_terms = {m: sp.simplify(cf) for m, cf in K3_tw.terms() if sp.simplify(cf) != 0}
    assert set(k3_terms) == {(1, 0, 1, 0, 0, 1), (0, 1, 0, 1, 1, 0)}, k3_terms
    k3 = k3_terms[(1, 0, 1, 0, 0, 1)]
    assert sp.simplify(k3 - k3_terms[(0, 1, 0, 1, 1, 0)]) == 0
    k4_terms = {m: sp.simplify(cf) for m, cf in K4_tw.terms() if sp.simplify(cf) != 0}
    allowed = {
        (2, 2, 0, 0, 0, 0): "d_AA",
        (0, 0, 2, 2, 0, 0): "d_BB",
        (1, 1, 1, 1, 0, 0): "d_AB",
        (1, 1, 0, 0, 1, 1): "d_AC",
        (0, 0, 1, 1, 1, 1): "d_BC",
        (0, 0, 0, 0, 2, 2): "d_CC",
    }
    extra = set(k4_terms) - set(allowed)
    assert not extra, f"non-diagonal quartic terms survived: {extra}"
    d = {name: sp.simplify(k4_terms.get(m, sp.Integer(0))) for m, name in allowed.items()}
    assert sp.simplify(d["d_AA"] - d["d_BB"]) == 0, "reflection symmetry y -> -y"
    assert sp.simplify(d["d_AC"] - d["d_BC"]) == 0, "reflection symmetry y -> -y"
    for name, value in d.items():
        assert sp.simplify(sp.im(value)) == 0, (name, value)

    w3_terms = {m: sp.simplify(cf) for m, cf in monomials(W3).items()}
    return {
        "V": (V0, V2, V3, V4),
        "H3": H3,
        "H4": H4,
        "W3": W3,
        "K3": K3,
        "K4": K4,
        "k3": sp.simplify(k3),
        "d_AA": d["d_AA"],
        "d_AB": d["d_AB"],
        "d_AC": d["d_AC"],
        "d_CC": d["d_CC"],
        "w3_terms": w3_terms,
    }


HEADER = '''"""GENERATED FILE - do not edit. Coefficients of the second-order normal form.

Regenerate with ``python -m swingspring_mj.theory._derive_normal_form2`` (sympy derivation in
``swingspring_mj/theory/_derive_normal_form2.py``; the docstring there explains every step).

Normal-form Hamiltonian per unit mass in three-wave variables (m), rotating frame::

    K = omega_R sigma |C|^2 + k3 (A B C* + A* B* C)
        + d_AA (|A|^4 + |B|^4) + d_AB |A|^2 |B|^2 + d_AC (|A|^2 + |B|^2) |C|^2 + d_CC |C|^4,

with ``{A, A*} = {B, B*} = {C, C*} = i / omega_R``. ``W3_TERMS`` lists the generator of the
near-identity transformation as ``(powers of (a, a*, b, b*, c, c*), coefficient function)``
in the full (non-rotating) variables ``a = x - i p_x/omega_R``, ...,
``c = sqrt(omega_Z/(2 omega_R)) (z - i p_z/omega_Z)``.
"""

from __future__ import annotations

import math

__all__ = ["W3_TERMS", "normal_form_coefficients"]


def _freqs(m: float, l: float, g: float, k: float) -> tuple[float, float]:
    return math.sqrt(g / l), math.sqrt(k / m)
'''


def _code(expr: sp.Expr) -> str:
    return sp.pycode(sp.nsimplify(expr), fully_qualified_modules=True)


def _ruff_format(src: str) -> str:
    """``src`` passed through ``ruff format`` (the project's style) when ruff is installed."""
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    try:
        out = subprocess.run(
            [ruff, "format", "--line-length", "100", "-"],
            input=src,
            capture_output=True,
            text=True,
            check=True,
        )
    except (OSError, subprocess.CalledProcessError):
        return src
    return out.stdout


def render_module(res: dict) -> str:
    """Python source of the coefficient module from :func:`derive`'s result."""
    lines = [HEADER]
    lines.append("\ndef normal_form_coefficients(m: float, l: float, g: float, k: float) -> dict:")
    lines.append(
        '    """``k3`` (1/(m s^2)) and ``d_AA, d_AB, d_AC, d_CC`` (1/(m^2 s^2)), per unit mass."""'
    )
    lines.append("    omega_R, omega_Z = _freqs(m, l, g, k)")
    lines.append("    return {")
    for name in ("k3", "d_AA", "d_AB", "d_AC", "d_CC"):
        lines.append(f'        "{name}": {_code(res[name])},')
    lines.append("    }")
    lines.append("\n")
    lines.append("# the generator W3 of the near-identity transformation, monomial by monomial")
    # the coefficients of W3 are i times real expressions or real: write complex code
    entries = []
    for mono_pow, cf in sorted(res["w3_terms"].items()):
        re_part, im_part = (sp.simplify(p) for p in sp.expand_complex(cf).as_real_imag())
        fn = (
            f"    ({mono_pow}, lambda omega_R, omega_Z, l: complex({_code(re_part)}, "
            f"{_code(im_part)})),"
        )
        entries.append(fn)
    lines.append("W3_TERMS = (")
    lines.extend(entries)
    lines.append(")")
    lines.append(
        '"""``(powers of (a, a*, b, b*, c, c*), coefficient(omega_R, omega_Z, l))`` of W3,'
        ' 1/(m s)."""'
    )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the committed module")
    ap.add_argument("--print", action="store_true", help="print the coefficients")
    args = ap.parse_args(argv)
    res = derive()
    src = _ruff_format(render_module(res))
    if args.print:
        for name in ("k3", "d_AA", "d_AB", "d_AC", "d_CC"):
            print(f"{name} = {sp.factor(res[name])}")
        print("W3 =", res["W3"])
    if args.check:
        ok = OUT.exists() and OUT.read_text() == src
        print("up to date" if ok else f"{OUT} differs from the derivation")
        return 0 if ok else 1
    OUT.write_text(src)
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
