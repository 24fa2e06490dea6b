"""An Optuna study of S0's impulsiveness Γ (method M4), ask and tell: each Optuna trial is one
temper experiment, M4 at the suggested Γ on the cube and the ball, driven with
``temper.submit`` and pruned on its streamed records.

The objective is the mean number of trials a run takes to its decision, plus a penalty of 100
trials for each wrong decision (the cube is graspable and the ball is not, science §3.9).
Every run's end is reported to Optuna as an intermediate value (the running mean so far); a
study that prunes stops the experiment at once (``handle.cancel()``).

    pip install optuna
    python optuna_gamma.py [--trials 8] [--seeds 3]
"""

import argparse

import optuna

import temper

EXPERIMENT = """
name = "optuna-gamma"
kind = "graspability"
seed = {seed}
[graspability]
objects = ["cube", "ball"]
seeds = {seeds}
pair_source = "fixture"
resolution = [160, 120]
[[graspability.methods]]
method = "M4"
gamma = [{gamma!r}]
[[rigs]]
id = "rig0"
kind = "sim"
"""

#: The truth a decision is judged by (the default experiment's `graspable`).
GRASPABLE = {"cube": True, "pin": True, "ball": False}
WRONG = 100.0


def objective(trial, seeds, seed):
    gamma = trial.suggest_float("gamma", 0.01, 100.0, log=True)
    costs, objects = [], {}
    with temper.submit(EXPERIMENT.format(seed=seed, seeds=seeds, gamma=gamma)) as h:
        for record in h.stream():
            kind = record["event"]
            if kind == "run-started":
                objects[record["run_id"]] = record["setting"].split()[0]
            elif kind == "trial" and record["decision"] in ("graspable", "not-graspable", "exhausted"):
                obj = objects.get(record["run_id"], "cube")
                right = (record["decision"] == "graspable") == GRASPABLE.get(obj, True)
                costs.append(record["trial"] + (0.0 if right else WRONG))
                trial.report(sum(costs) / len(costs), step=len(costs))
                if trial.should_prune():
                    h.cancel()
                    raise optuna.TrialPruned()
        result = h.result()
    if result.state != "finished":
        raise RuntimeError(f"the experiment {result.state}: {result.reason}")
    return sum(costs) / len(costs)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--trials", type=int, default=8)
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--seed", type=int, default=2014)
    a = p.parse_args()
    study = optuna.create_study(direction="minimize", pruner=optuna.pruners.MedianPruner(
        n_startup_trials=2))
    for _ in range(a.trials):
        t = study.ask()
        try:
            value = objective(t, a.seeds, a.seed)
        except optuna.TrialPruned:
            study.tell(t, state=optuna.trial.TrialState.PRUNED)
            print(f"trial {t.number}: Γ = {t.params['gamma']:.3g} pruned")
            continue
        study.tell(t, value)
        print(f"trial {t.number}: Γ = {t.params['gamma']:.3g} → {value:.1f} trials a decision")
    print(f"best: Γ = {study.best_params['gamma']:.3g} ({study.best_value:.1f})")
    print(study.trials_dataframe()[["number", "params_gamma", "value", "state"]])


if __name__ == "__main__":
    main()
