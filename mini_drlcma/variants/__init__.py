"""Variants of the method, each extending the paper's classes by subclassing.

- :mod:`.additions`: sep-CMA-ES, a fixed σ₀, CMA-ES from a zero head, the
  re-scored selection rule (not in the paper; every variant below builds on it)
- :mod:`.sep_cmaes`: sep-CMA-ES, a diagonal covariance (Ros & Hansen 2008)
- :mod:`.released_code`: what the authors' released code does on Magman
- :mod:`.conv`, :mod:`.distill`, :mod:`.pixels`: the pixel DQN of [dB20]
  Table 2 (the conv encoder, the KL-distilled head, MinAtar)

No module of the paper's path imports from here.
"""
