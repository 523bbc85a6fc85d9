#!/usr/bin/env python3
"""PPO in PyTorch on an xacktr VectorEnv, in the style of CleanRL's ppo_atari.py (one file, the
Nature CNN, GAE, clipped surrogate, annealed learning rate). No demonstrations: this is the
baseline a PyTorch user would write first (docs/python.md has a measured run).

    PYTHONPATH=build/release-native/python /usr/bin/python3 examples/python/ppo_torch.py \
        --env-id maze:my-way-home-very-sparse --total-steps 2000000
"""

import argparse
import time

import numpy as np
import torch
from torch import nn

import xacktr


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env-id", default="maze:my-way-home-very-sparse")
    p.add_argument("--total-steps", type=int, default=2_000_000, help="agent steps over all envs")
    p.add_argument("--num-envs", type=int, default=8)
    p.add_argument("--num-threads", type=int, default=1, help="actor threads of the VectorEnv")
    p.add_argument("--num-steps", type=int, default=128, help="rollout length per env")
    p.add_argument("--lr", type=float, default=2.5e-4)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--gae-lambda", type=float, default=0.95)
    p.add_argument("--minibatches", type=int, default=4)
    p.add_argument("--epochs", type=int, default=4)
    p.add_argument("--clip", type=float, default=0.1)
    p.add_argument("--ent-coef", type=float, default=0.01)
    p.add_argument("--vf-coef", type=float, default=0.5)
    p.add_argument("--max-grad-norm", type=float, default=0.5)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--torch-threads", type=int, default=1)
    return p.parse_args(argv)


class Agent(nn.Module):
    """The Nature CNN (the paper's network): 3 conv layers, 512 hidden units, policy and value heads."""

    def __init__(self, channels, num_actions):
        super().__init__()
        self.body = nn.Sequential(
            nn.Conv2d(channels, 32, 8, stride=4), nn.ReLU(),
            nn.Conv2d(32, 64, 4, stride=2), nn.ReLU(),
            nn.Conv2d(64, 64, 3, stride=1), nn.ReLU(), nn.Flatten(),
            nn.Linear(64 * 7 * 7, 512), nn.ReLU())
        self.policy = nn.Linear(512, num_actions)
        self.value = nn.Linear(512, 1)

    def forward(self, obs):
        h = self.body(obs.float() / 255.0)
        return self.policy(h), self.value(h).squeeze(-1)


def main(argv=None):
    args = parse_args(argv)
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.torch_threads)
    envs = xacktr.VectorEnv(args.env_id, args.num_envs, num_threads=args.num_threads, seed=args.seed)
    shape = envs.single_observation_space.shape
    agent = Agent(shape[0], envs.single_action_space.n)
    optimizer = torch.optim.Adam(agent.parameters(), lr=args.lr, eps=1e-5)
    n, t_len = args.num_envs, args.num_steps
    obs_buf = torch.zeros((t_len, n, *shape), dtype=torch.uint8)
    act_buf = torch.zeros((t_len, n), dtype=torch.long)
    logp_buf, rew_buf, done_buf, val_buf = (torch.zeros((t_len, n)) for _ in range(4))
    obs, _ = envs.reset(seed=args.seed)
    next_obs = torch.tensor(obs)  # a copy: the VectorEnv's view is overwritten two steps later
    next_done = torch.zeros(n)
    updates = max(1, args.total_steps // (n * t_len))
    returns, start, loss = [], time.time(), torch.tensor(float("nan"))
    for update in range(1, updates + 1):
        for g in optimizer.param_groups:
            g["lr"] = args.lr * (1.0 - (update - 1.0) / updates)
        for t in range(t_len):
            obs_buf[t], done_buf[t] = next_obs, next_done
            with torch.no_grad():
                logits, value = agent(next_obs)
            dist = torch.distributions.Categorical(logits=logits)
            action = dist.sample()
            act_buf[t], logp_buf[t], val_buf[t] = action, dist.log_prob(action), value
            obs, reward, terminated, truncated, info = envs.step(action.numpy())
            rew_buf[t] = torch.tensor(reward)
            done = terminated | truncated
            next_obs, next_done = torch.tensor(obs), torch.tensor(done, dtype=torch.float32)
            returns.extend(info["episode_return"][done].tolist())
        with torch.no_grad():  # GAE(lambda), bootstrapped from V of the next observation
            next_value = agent(next_obs)[1]
            adv = torch.zeros((t_len, n))
            last = torch.zeros(n)
            for t in reversed(range(t_len)):
                nonterminal = 1.0 - (next_done if t == t_len - 1 else done_buf[t + 1])
                nv = next_value if t == t_len - 1 else val_buf[t + 1]
                delta = rew_buf[t] + args.gamma * nv * nonterminal - val_buf[t]
                last = delta + args.gamma * args.gae_lambda * nonterminal * last
                adv[t] = last
            ret = adv + val_buf
        b_obs, b_act = obs_buf.reshape(-1, *shape), act_buf.reshape(-1)
        b_logp, b_adv, b_ret = logp_buf.reshape(-1), adv.reshape(-1), ret.reshape(-1)
        batch = n * t_len
        mb = batch // args.minibatches
        for _ in range(args.epochs):
            for idx in torch.randperm(batch).split(mb):
                logits, value = agent(b_obs[idx])
                dist = torch.distributions.Categorical(logits=logits)
                ratio = (dist.log_prob(b_act[idx]) - b_logp[idx]).exp()
                a = b_adv[idx]
                a = (a - a.mean()) / (a.std() + 1e-8)
                pg = torch.max(-a * ratio, -a * ratio.clamp(1 - args.clip, 1 + args.clip)).mean()
                loss = pg + args.vf_coef * 0.5 * ((value - b_ret[idx]) ** 2).mean() - args.ent_coef * dist.entropy().mean()
                optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), args.max_grad_norm)
                optimizer.step()
        steps = update * batch
        recent = returns[-100:]
        mean = float(np.mean(recent)) if recent else float("nan")
        print(f"update {update}/{updates} steps {steps} episodes {len(returns)} "
              f"return(last 100) {mean:.3f} steps/s {steps / (time.time() - start):.0f}", flush=True)
    return {"updates": updates, "episode_returns": returns, "last_loss": float(loss)}


if __name__ == "__main__":
    main()
