#!/usr/bin/env python3
"""Behavioural cloning in PyTorch from an xacktr expert dataset: the Nature CNN trained with
cross-entropy on the demonstrations' (observation, action) pairs, then evaluated on held-out
episode seeds of the same game.

    xacktr expert solve maze:my-way-home-very-sparse --episodes 66 --out expert.xexp
    PYTHONPATH=build/release-native/python /usr/bin/python3 examples/python/bc_torch.py expert.xexp
    ... bc_torch.py cart.xexp --save bc.pt     # then ppo_torch.py --init bc.pt fine-tunes it
"""

import argparse

import numpy as np
import torch
from torch import nn

import xacktr
from ppo_torch import Agent, report_evaluation, save_agent


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dataset")
    p.add_argument("--epochs", type=int, default=10)
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--eval-episodes", type=int, default=20)
    p.add_argument("--eval-seed", type=int, default=9001)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--torch-threads", type=int, default=1)
    p.add_argument("--save", help="write the cloned network here (ppo_torch.py --init loads it)")
    return p.parse_args(argv)


def main(argv=None):
    args = parse_args(argv)
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.torch_threads)
    ds = xacktr.ExpertDataset(args.dataset)
    trajectories = list(ds)  # replays every demonstration once
    obs = torch.tensor(np.concatenate([t["observations"][:-1] for t in trajectories]))
    actions = torch.tensor(np.concatenate([t["actions"] for t in trajectories]))
    agent = Agent(ds.meta["observation_shape"][0], ds.meta["num_actions"])
    optimizer = torch.optim.Adam(agent.parameters(), lr=args.lr)
    losses = []
    for epoch in range(args.epochs):
        total = 0.0
        for idx in torch.randperm(len(actions)).split(args.batch):
            loss = nn.functional.cross_entropy(agent(obs[idx])[0], actions[idx])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += loss.item() * len(idx)
        losses.append(total / len(actions))
        print(f"epoch {epoch + 1}/{args.epochs}: loss {losses[-1]:.4f} over {len(actions)} steps", flush=True)

    if args.save:
        save_agent(agent, args.save, ds.meta["env_id"], ds.meta["observation_shape"][0], ds.meta["num_actions"])
    # The evaluation envs preprocess as the demonstrations were recorded.
    returns, bits = report_evaluation(agent, ds.meta["env_id"], args.eval_episodes, args.eval_seed,
                                      ds.meta["preprocess"])
    return {"losses": losses, "eval_returns": returns, "eval_milestones": bits}

if __name__ == "__main__":
    main()
