"""Chapter 4's claims: the affine moving-window filtering of §4.4 and the filters against the UKF of
§4.5 (Tables 4.4/4.5), judged on a study's aggregate (MAE/MSE per condition and method)."""
from __future__ import annotations

from workbench.experiments.thesis import judges as J
from workbench.experiments.thesis.readings import Claim, Reading
from workbench.experiments.grid.claims import cell_mean

__all__ = ["CLAIMS"]

_POSITION = ("mae_q", "mse_q")
_ALL = ("mae_q", "mse_q", "mae_qd", "mse_qd")


def _cells(summary, err, cond, method, metrics_) -> dict:
    return {f"{cond} {m}": cell_mean(summary, err, cond, method, m) for m in metrics_}


def _better(summary, err, conds, winner, rivals, metrics_) -> J.Verdict:
    win = {k: v for c in conds for k, v in _cells(summary, err, c, winner, metrics_).items()}
    riv = {r: {k: v for c in conds for k, v in _cells(summary, err, c, r, metrics_).items()} for r in rivals}
    return J.better_everywhere(win, riv)


# ---------------------------------------------------------------------------------------- §4.4
def _affine(motions):
    def evaluate(r):
        s = r["noise-affine"].summary
        conds = [f"{m}: {n}" for m in motions for n in ("no noise", "uniform")]
        return _better(s, "true", conds, "affine-adaptive", ["affine-pid"], _POSITION)
    return evaluate


def _very_slow(r):
    s = r["noise-affine"].summary
    verdict = _better(s, "true", ["very-slow: uniform"], "affine-pid", ["affine-adaptive"], _POSITION)
    note = _better(s, "true", ["very-slow: no noise"], "affine-pid", ["affine-adaptive"], _POSITION)
    return verdict.with_reason(f"uniform noise: {verdict.reason}. Note, without noise: {note.outcome} ({note.reason})")


_P_FAST = ("fast: “It is evident that in this case the adaptivity well improved the control quality in the noisy "
           "case, too” (§4.4, Figs. 4.1, 4.2); slow: “the tracking error of the adaptive motion slightly increased "
           "due to the measurement noise. However, it is much better than that of the non-adaptive one” (§4.4, "
           "Fig. 4.4)")
_RULE_44 = "better = MAE and MSE of the true position error more than 5 % lower, noise-free and with uniform noise N_A = 6e-3"

NOISE_AFFINE = (
    Claim("vdp-noise-affine", "adaptivity helps for fast and slow motion", "§4.4, Figs. 4.1–4.6",
          (Reading("fast motion, ω = 2 rad/s (a reading)", _P_FAST, _RULE_44, ("noise-affine",), _affine(("fast",))),
           Reading("slow motion, ω = 0.5 rad/s (a reading)", _P_FAST, _RULE_44, ("noise-affine",), _affine(("slow",))))),
    Claim("vdp-noise-affine", "for very slow motion plain PID is better (the noise fed back)", "§4.4, Figs. 4.7–4.9",
          (Reading("very slow motion, ω = 0.05 rad/s (a reading), with the uniform measurement noise",
                   "“for very slow motion, i.e., for keeping the system in a static position, application of the "
                   "adaptive control makes not sense because it feeds back unnecessary noise components” (§4.4, "
                   "Figs. 4.7, 4.8)", "better = PID's MAE and MSE of the true position error more than 5 % lower "
                   "with uniform noise N_A = 6e-3 (the noise-free case is a note)", ("noise-affine",), _very_slow),)),
)


# ---------------------------------------------------------------------------------------- §4.5
_UKF = "ukf-thesis-2z"
_SENSITIVITY = ("ukf-thesis", "ukf-standard", "ukf-thesis-2z-L12", "ukf-standard-L12")
_NOISY = ("gaussian 1e-4", "logistic 1e-4")


def _fpi1(summary, err) -> str:
    """FPI-1: ``fpi-1`` where it completed everywhere, else the warm-up variant (``fpi-1`` diverges from rest)."""
    for m in ("fpi-1", "fpi-1-warmup"):
        if m in summary["methods"] and all(cell_mean(summary, err, c, m, "mae_q") is not None
                                           for c in summary["conditions"]):
            return m
    return "fpi-1-warmup"


def _sensitivity(summary, err, cond, winner_is_ukf: bool, metrics_) -> str:
    out = []
    for ukf in (m for m in _SENSITIVITY if m in summary["methods"]):
        if winner_is_ukf:
            v = _better(summary, err, [cond], ukf, [_fpi1(summary, err), "fpi-2"], metrics_)
        else:
            v = _better(summary, err, list(_NOISY), "fpi-2", [_fpi1(summary, err), ukf], metrics_)
        out.append(f"{ukf}: {v.outcome}")
    return ("; sensitivity (not readings): " + ", ".join(out)) if out else ""


def _ukf_best(err):
    def evaluate(r):
        s = r["filters"].summary
        verdict = _better(s, err, ["no noise"], _UKF, [_fpi1(s, err), "fpi-2"], _POSITION)
        return verdict.with_reason(verdict.reason + _sensitivity(s, err, "no noise", True, _POSITION))
    return evaluate


def _fpi2_best(err):
    def evaluate(r):
        s = r["filters"].summary
        verdict = _better(s, err, list(_NOISY), "fpi-2", [_fpi1(s, err), _UKF], _ALL)
        return verdict.with_reason(verdict.reason[:600] + _sensitivity(s, err, "", False, _ALL))
    return evaluate


def _ukf_grows(err):
    def evaluate(r):
        s = r["filters"].summary

        def growth(method, cond):
            base, v = cell_mean(s, err, "no noise", method, "mae_qd"), cell_mean(s, err, cond, method, "mae_qd")
            return None if base is None or v is None or base <= 0 else v / base
        parts = [_ukf_grows_one(growth, f) for f in (_fpi1(s, err), "fpi-2")]
        return J.all_of(parts)
    return evaluate


def _ukf_grows_one(growth, fpi):
    win = {f"{c} growth of MAE(q̇ error) {fpi}": growth(fpi, c) for c in _NOISY}
    riv = {_UKF: {k: growth(_UKF, k.split(" growth")[0]) for k in win}}
    return J.better_everywhere(win, riv)


_T44 = "FPI-1 0.003477 / FPI-2 0.00069472 / UKF 0.00036234 (MAE, no noise)"
_P_WHICH = {
    "true": ("the error of the realized (true) state — “the errors characterize the differences in the initial "
             "conditions of the nominal trajectories and the realized ones” (§4.5.2; “realized” = q(t), against the "
             "“observed noisy signal q_o(t)”, §4.5.1 I)"),
    "estimate": ("the error of each method's own estimate — the only measure under which “the FPI-2 method produced "
                 "comparable precision” to the UKF without noise (§4.5.2.1) and FPI-2's Table 4.4 value (6.9e-4) is of "
                 "the order measured"),
}
_P_UKF = ("“The tables reveal that for small noise amplitudes the UKF yielded the best solution for trajectory tracking” "
          "(§4.5.2.3, Table 4.4); UKF of Table 4.2 with z = [q̇ by difference, q], R_Noise ∈ ℝ^{2×2} = [10⁻²; 10⁻³] and "
          "the differentiated velocity's noise (4.20) (§4.5.1 III, 4.5.1.1)")
_P_FPI2 = ("“When a Gaussian noise of higher amplitude appeared, the method FPI-2 made better result than the UKF. "
           "Furthermore, when the noise distribution was changed from Gaussian …, the FPI-2 method gave much better "
           "solution than the UKF. With regard to the velocity tracking error … for the Logistic distribution it "
           "yielded considerably worst result than the FPI-2 (the best) and the FPI-1 method” (§4.5.2.3, Tables 4.4, 4.5)")
_P_GROW = ("“For higher noise amplitude the UKF became more sensitive” (§4.5.2.3, Table 4.5: UKF MAE(q̇) 0.00355 → "
           "0.0656 / 0.174, FPI-2 0.00347 → 0.0051 / 0.0084)")
_RULE_UKF = (f"UKF = {_UKF} (the printed two-component z); best = MAE and MSE of the position error more than 5 % "
             "below FPI-1's and FPI-2's; FPI-1 = fpi-1, or fpi-1-warmup where fpi-1 diverges from rest")
_RULE_FPI2 = (f"best = MAE and MSE of position and velocity more than 5 % below FPI-1's and {_UKF}'s, at Gaussian and "
              "at logistic noise 1e-4")
_RULE_GROW = "grows most = MAE(q̇ error)(noisy)/MAE(q̇ error)(no noise) of the UKF > each FPI's by more than 5 %"


def _by_error(fn, name_prefix: str, passage: str, rule: str) -> tuple[Reading, ...]:
    return tuple(Reading(f"{name_prefix}, judged on {_P_WHICH[err]}", passage, rule, ("filters",), fn(err))
                 for err in ("true", "estimate"))


FILTERS = (
    Claim("vdp-filters-vs-ukf", "UKF best without noise", f"Table 4.4: {_T44}",
          _by_error(_ukf_best, "no noise", _P_UKF, _RULE_UKF)),
    Claim("vdp-filters-vs-ukf", "FPI-2 best at Gaussian 1e-4 and logistic 1e-4", "Tables 4.4, 4.5",
          _by_error(_fpi2_best, "noise 1e-4", _P_FPI2, _RULE_FPI2)),
    Claim("vdp-filters-vs-ukf", "the UKF's velocity error grows most with noise", "Table 4.5",
          _by_error(_ukf_grows, "noise 1e-4 against none", _P_GROW, _RULE_GROW)),
)

CLAIMS = NOISE_AFFINE + FILTERS
