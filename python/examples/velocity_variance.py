# %% [markdown]
# # The paper's Fig. 12 from Python: velocity variance, BINC against Boids
#
# From random initial velocities, how fast does each controller bring the
# swarm to a common velocity? The paper (R6) reports BINC's velocity variance
# 21.6 % lower than Boids' within the first minute. This regenerates the
# figure from a sweep: both controllers over BINC networking, the same seeds.
#
#     pip install ./python matplotlib
#     python python/examples/velocity_variance.py            # N = 520, 180 s, 5 seeds (the paper's setting)
#     python python/examples/velocity_variance.py --quick    # N = 60, 60 s, 2 seeds, in seconds

# %%
import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import binc

parser = argparse.ArgumentParser()
parser.add_argument("--quick", action="store_true", help="a small swarm, short runs")
parser.add_argument("--out", default="velocity_variance.png")
args = parser.parse_args()
n, duration, seeds, side = (60, 60, 2, 1500) if args.quick else (520, 180, 5, None)

# %% The configurations: one per controller and seed, as experiments/variance.toml has them.
base = binc.scenario("straight")
overrides = dict(
    network__protocol="binc",
    traffic__flows=0,
    swarm__initial_velocity="random",
    swarm__n=n,
    sim__duration_s=duration,
    output__trajectory_interval_s=0,
)
if side:
    overrides["swarm__area_side_m"] = side
configs = [
    binc.resolve(base, control__algorithm=control, seed=seed, **overrides)
    for control in ("binc", "boids")
    for seed in range(1, seeds + 1)
]

# %% One sweep, every core; a row per run and sample.
ts = binc.sweep(configs, timeseries=True)

# %% Mean over seeds, per controller, and the first minute's comparison.
mean = ts.groupby(["control", "time_s"])["velocity_variance"].mean().unstack(0)
first_minute = mean[mean.index <= 60].mean()
lower = 100 * (1 - first_minute["binc"] / first_minute["boids"])
print(f"mean velocity variance over the first minute: BINC {first_minute['binc']:.2f}, "
      f"Boids {first_minute['boids']:.2f} m^2/s^2: BINC {lower:.1f} % lower (the paper: 21.6 %)")

# %% The figure.
fig, ax = plt.subplots(figsize=(7, 4))
for control, label in (("binc", "BINC"), ("boids", "Boids")):
    ax.plot(mean.index, mean[control], label=f"{label} (mean of {seeds} seeds)")
ax.axvspan(0, 60, color="0.92", label="first minute (the paper's -21.6 %)")
ax.set_xlabel("Time (s)")
ax.set_ylabel("Velocity variance (m$^2$/s$^2$)")
ax.set_title(f"Velocity variance from random initial velocities (N = {n})")
ax.legend()
fig.tight_layout()
fig.savefig(args.out, dpi=120)
print(f"figure: {args.out}")
