"""Rosenbrock tableaus (RODAS4, Rodas5P) and their C definitions."""

from __future__ import annotations

# Tableaus (rodas.f form: stage arguments A, stage couplings C/h, nodes alpha, time
# derivative weights d, dense-output rows H; the last stage's k is the error estimate)
# ---------------------------------------------------------------------------------------


def _stiffly_accurate(a_last: list[float], n_extra: int) -> list[list[float]]:
    # The stages after the last "real" one are evaluated at the previous argument plus
    # the previous k (rodas.f / OrdinaryDiffEq): their A rows are a_last, 1, 1, ...
    return [a_last + [1.0] * m for m in range(1, n_extra + 1)]


#: Tableau used by simulate(method="rosenbrock").
DEFAULT_TABLEAU = "rodas5p"

_RODAS4_A5 = [1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950]
#: RODAS4, Hairer & Wanner, rodas.f (METH = 1): order 4(3), 6 stages, dense output of
#: order 3.
RODAS4 = {
    "name": "RODAS4",
    "gamma": 0.25,
    "A": [
        [],
        [1.544],
        [0.9466785280815826, 0.2557011698983284],
        [3.314825187068521, 2.896124015972201, 0.9986419139977817],
        _RODAS4_A5,
        *_stiffly_accurate(_RODAS4_A5, 1),
    ],
    "C": [
        [],
        [-5.6688],
        [-2.430093356833875, -0.2063599157091915],
        [-0.1073529058151375, -9.594562251023355, -20.47028614809616],
        [7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160],
        [
            8.083246795921522,
            -7.981132988064893,
            -31.52159432874371,
            16.31930543123136,
            -6.058818238834054,
        ],
    ],
    "alpha": [0.0, 0.386, 0.21, 0.63, 1.0, 1.0],
    "d": [0.25, -0.1043, 0.1035, -0.3620000000000023e-01, 0.0, 0.0],
    "H": [
        [
            10.12623508344586,
            -7.487995877610167,
            -34.80091861555747,
            -7.992771707568823,
            1.025137723295662,
            0.0,
        ],
        [
            -0.6762803392801253,
            6.087714651680015,
            16.43084320892478,
            24.76722511418386,
            -6.594389125716872,
            0.0,
        ],
    ],
    "order": 4,
}

_RODAS5P_A6 = [
    -7.502846399306121,
    2.561846144803919,
    -11.627539656261098,
    -0.18268767659942256,
    0.030198172008377946,
]
#: Rodas5P, Steinebach (2023; the coefficients of OrdinaryDiffEq.jl): order 5(4),
#: 8 stages, dense output of order 4, built to avoid RODAS4's order reduction on stiff
#: problems.
RODAS5P = {
    "name": "Rodas5P",
    "gamma": 0.21193756319429014,
    "A": [
        [],
        [3.0],
        [2.849394379747939, 0.45842242204463923],
        [-6.954028509809101, 2.489845061869568, -10.358996098473584],
        [2.8029986275628964, 0.5072464736228206, -0.3988312541770524, -0.04721187230404641],
        _RODAS5P_A6,
        *_stiffly_accurate(_RODAS5P_A6, 2),
    ],
    "C": [
        [],
        [-14.155112264123755],
        [-17.97296035885952, -2.859693295451294],
        [147.12150275711716, -1.41221402718213, 71.68940251302358],
        [165.43517024871676, -0.4592823456491126, 42.90938336958603, -5.961986721573306],
        [
            24.854864614690072,
            -3.0009227002832186,
            47.4931110020768,
            5.5814197821558125,
            -0.6610691825249471,
        ],
        [
            30.91273214028599,
            -3.1208243349937974,
            77.79954646070892,
            34.28646028294783,
            -19.097331116725623,
            -28.087943162872662,
        ],
        [
            37.80277123390563,
            -3.2571969029072276,
            112.26918849496327,
            66.9347231244047,
            -40.06618937091002,
            -54.66780262877968,
            -9.48861652309627,
        ],
    ],
    "alpha": [
        0.0,
        0.6358126895828704,
        0.4095798393397535,
        0.9769306725060716,
        0.4288403609558664,
        1.0,
        1.0,
        1.0,
    ],
    "d": [
        0.21193756319429014,
        -0.42387512638858027,
        -0.3384627126235924,
        1.8046452872882734,
        2.325825639765069,
        0.0,
        0.0,
        0.0,
    ],
    "H": [
        [
            25.948786856663858,
            -2.5579724845846235,
            10.433815404888879,
            -2.3679251022685204,
            0.524948541321073,
            1.1241088310450404,
            0.4272876194431874,
            -0.17202221070155493,
        ],
        [
            -9.91568850695171,
            -0.9689944594115154,
            3.0438037242978453,
            -24.495224566215796,
            20.176138334709044,
            15.98066361424651,
            -6.789040303419874,
            -6.710236069923372,
        ],
        [
            11.419903575922262,
            2.8879645146136994,
            72.92137995996029,
            80.12511834622643,
            -52.072871366152654,
            -59.78993625266729,
            -0.15582684282751913,
            4.883087185713722,
        ],
    ],
    "order": 5,
}

#: Tableaus by name.
TABLEAUS = {"rodas4": RODAS4, "rodas5p": RODAS5P}


def _c_matrix(rows: list[list[float]], n: int) -> str:
    body = ",\n  ".join(
        "{" + ", ".join(repr(float(v)) for v in (list(r) + [0.0] * (n - len(r)))) + "}"
        for r in rows
    )
    return "{\n  " + body + "\n}"


def tableau_source(tab: dict) -> str:
    """C definitions (NS, NQ, GAMMA, RA, RC, RALPHA, RD, RH, ERR_EXP) of a tableau."""
    ns, nq = len(tab["alpha"]), len(tab["H"])
    if not (len(tab["A"]) == len(tab["C"]) == len(tab["d"]) == ns):
        raise ValueError(f"inconsistent tableau {tab['name']}")
    vec = lambda v: "{" + ", ".join(repr(float(x)) for x in v) + "}"  # noqa: E731
    return "\n".join(
        [
            f"/* {tab['name']} */",
            f"#define NS {ns}",
            f"#define NQ {nq}",
            f"#define ERR_EXP (1.0 / {tab['order']}.0)",
            f"static const double GAMMA = {tab['gamma']!r};",
            f"static const double RA[NS][NS] = {_c_matrix(tab['A'], ns)};",
            f"static const double RC[NS][NS] = {_c_matrix(tab['C'], ns)};",
            f"static const double RALPHA[NS] = {vec(tab['alpha'])};",
            f"static const double RD[NS] = {vec(tab['d'])};",
            f"static const double RH[NQ][NS] = {_c_matrix(tab['H'], ns)};",
        ]
    )
