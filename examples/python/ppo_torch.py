#!/usr/bin/env python3
"""PPO in PyTorch on an xacktr VectorEnv, in the style of CleanRL's ppo_atari.py (one file, the
Nature CNN, GAE, clipped surrogate, annealed learning rate). Without --init, no demonstrations:
the baseline a PyTorch user would write first; with --init, it fine-tunes a network that
bc_torch.py cloned from demonstrations (docs/python.md has measured runs of both).

    PYTHONPATH=build/release-native/python /usr/bin/python3 examples/python/ppo_torch.py \
        --env-id maze:my-way-home-very-sparse --total-steps 2000000
    ... ppo_torch.py --env-id cart:montezuma-like --clip-rewards --init bc.pt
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
    p.add_argument("--num-threads", type=int, default=1, help="threads stepping the VectorEnv, the calling one included")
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
    p.add_argument("--clip-rewards", action="store_true", help="learn from sign(reward), as Atari agents do")
    p.add_argument("--init", help="start from a network saved by bc_torch.py --save (same game)")
    p.add_argument("--save", help="write the trained network here (loadable by --init)")
    p.add_argument("--eval-episodes", type=int, default=20, help="final evaluation (0: none)")
    p.add_argument("--eval-seed", type=int, default=9001, help="episode seeds of the final evaluation")
    return p.parse_args(argv)


def load_agent(path, env_id, channels, num_actions):
    """The network bc_torch.py --save wrote, checked against the game it is to play."""
    saved = torch.load(path)
    if saved["env_id"] != env_id or saved["num_actions"] != num_actions or saved["channels"] != channels:
        raise ValueError(f"{path}: a network for {saved['env_id']} ({saved['channels']} channels, "
                         f"{saved['num_actions']} actions), not {env_id}")
    agent = Agent(channels, num_actions)
    agent.load_state_dict(saved["state_dict"])
    return agent


def save_agent(agent, path, env_id, channels, num_actions):
    torch.save({"env_id": env_id, "channels": channels, "num_actions": num_actions,
                "state_dict": agent.state_dict()}, path)


def evaluate(agent, env_id, episodes, seed, preprocess=None):
    """One episode in each of `episodes` envs of a VectorEnv (episode seeds from `seed`, which the
    training must not use; `preprocess`: make's keywords), sampled actions: (returns, milestone
    bits, milestone names)."""
    envs = xacktr.VectorEnv(env_id, episodes, seed=seed, **(preprocess or {}))
    obs, _ = envs.reset()
    returns, bits = np.zeros(episodes), np.zeros(episodes, np.uint32)
    running = np.ones(episodes, bool)
    while running.any():
        with torch.no_grad():
            logits = agent(torch.tensor(obs))[0]
        obs, _, terminated, truncated, info = envs.step(torch.distributions.Categorical(logits=logits).sample().numpy())
        ended = (terminated | truncated) & running
        returns[ended], bits[ended] = info["episode_return"][ended], info["episode_milestones"][ended]
        running &= ~ended
    return returns, bits, envs.milestone_names


def milestone_counts(names, bits):
    """'key 3, door 0' over the episodes' milestone bits (info["episode_milestones"]); '' without."""
    return ", ".join(f"{n} {sum(1 for b in bits if b >> i & 1)}" for i, n in enumerate(names))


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
    num_actions = envs.single_action_space.n
    agent = (load_agent(args.init, args.env_id, shape[0], num_actions) if args.init
             else Agent(shape[0], num_actions))
    optimizer = torch.optim.Adam(agent.parameters(), lr=args.lr, eps=1e-5)
    n, t_len = args.num_envs, args.num_steps
    obs_buf = torch.zeros((t_len, n, *shape), dtype=torch.uint8)
    act_buf = torch.zeros((t_len, n), dtype=torch.long)
    logp_buf, rew_buf, done_buf, val_buf = (torch.zeros((t_len, n)) for _ in range(4))
    obs, _ = envs.reset(seed=args.seed)
    next_obs = torch.tensor(obs)  # a copy: the VectorEnv's view is overwritten two steps later
    next_done = torch.zeros(n)
    updates = max(1, args.total_steps // (n * t_len))
    returns, reached, start, loss = [], [], time.time(), torch.tensor(float("nan"))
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
            rew_buf[t] = torch.tensor(np.sign(reward) if args.clip_rewards else reward)
            done = terminated | truncated
            next_obs, next_done = torch.tensor(obs), torch.tensor(done, dtype=torch.float32)
            returns.extend(info["episode_return"][done].tolist())
            reached.extend(info["episode_milestones"][done].tolist())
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
        milestones = milestone_counts(envs.milestone_names, reached[-100:])
        print(f"update {update}/{updates} steps {steps} episodes {len(returns)} "
              f"return(last 100) {mean:.3f}{' (' + milestones + ')' if milestones else ''} "
              f"steps/s {steps / (time.time() - start):.0f}", flush=True)
    if args.save:
        save_agent(agent, args.save, args.env_id, shape[0], num_actions)
    result = {"updates": updates, "episode_returns": returns, "episode_milestones": reached, "last_loss": float(loss)}
    if args.eval_episodes > 0:
        result["eval_returns"], result["eval_milestones"] = report_evaluation(agent, args.env_id, args.eval_episodes,
                                                                              args.eval_seed)
    return result


def report_evaluation(agent, env_id, episodes, seed, preprocess=None):
    returns, bits, names = evaluate(agent, env_id, episodes, seed, preprocess)
    milestones = milestone_counts(names, bits)
    print(f"evaluation: {episodes} episodes from seed {seed}: mean return {returns.mean():.3f}, "
          f"{int((returns > 0).sum())} scored{' (' + milestones + ')' if milestones else ''}", flush=True)
    return returns.tolist(), bits.tolist()


if __name__ == "__main__":
    main()
