"""Variants of the method, each extending the paper's classes by subclassing.

- :mod:`.additions`: sep-CMA-ES, a fixed σ₀, CMA-ES from a zero head, the
  re-scored selection rule (not in the paper; the released-code, pixel and SRL
  variants build on it)
- :mod:`.sep_cmaes`: sep-CMA-ES, a diagonal covariance (Ros & Hansen 2008)
- :mod:`.released_code`: what the authors' released code does on Magman
- :mod:`.conv`, :mod:`.distill`, :mod:`.pixels`: the pixel DQN of [dB20]
  Table 2 (the conv encoder, the KL-distilled head, MinAtar)
- :mod:`.srl`: state representation learning objectives on s̄ ([dB18b]), on
  the pixel DQN
- :mod:`.shaped_exploration`, :mod:`.guided_cmaes`: [dB20] sec. 6's tighter
  combinations (CMA-ES shapes DDPG's parameter noise; DPG gradients guide
  CMA-ES's samples), and :mod:`.cem_rl`, their anchor (Pourchot & Sigaud 2019);
  these three build on the paper's Trial, not on the additions

No module of the paper's path imports from here.
"""
