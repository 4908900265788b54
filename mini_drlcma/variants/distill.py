"""The distilled policy head of [dB20] sec. 5 (Atari), after Parisotto et al. (2015).

On Atari the paper's DQN policy head is one linear layer right after the
convolution ([P18]): too many parameters for CMA-ES. So after the DRL phase a
*new* head with one hidden layer is trained to predict what the original head
predicts, on observations from the replay buffer, the encoder frozen:

    minimise  KL(π(·|o) ‖ π'(·|o)) = Σ_a π(a|o) (log π(a|o) − log π'(a|o)),
    mean over replay observations o,  π = softmax(original logits),
                                      π' = softmax(h'(s̄; θ'))

and CMA-ES then tunes only the new head's last layer. For that the new
head's hidden layer joins the frozen encoder (a :class:`ConvNet` with one more
dense ReLU layer), and its last layer becomes the head θ_a of the policy.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .conv import ConvNet
from ..mlp import MLP, ParamVector
from ..optim import Adam
from ..policy import Policy

BATCH_SIZE = 256   # replay observations per Adam step
HELD_OUT = 0.1     # fraction of the observations kept out of training, for the agreement
CHUNK = 1024       # observations per encoder call (the conv's patches of all at once are large)


def kl_divergence(teacher_logits: np.ndarray, student_logits: np.ndarray):
    """Mean over rows of KL(softmax(teacher) ‖ softmax(student)), both (B, K).

    Returns ``(loss, dstudent)`` with ``dstudent = (softmax(student) − softmax(teacher)) / B``;
    the teacher is a constant.
    """
    if teacher_logits.shape != student_logits.shape or teacher_logits.ndim != 2:
        raise ValueError(f"teacher and student logits must both be (B, K), "
                         f"got {teacher_logits.shape} and {student_logits.shape}")
    p, log_p = _softmax_and_log(teacher_logits)
    q, log_q = _softmax_and_log(student_logits)
    batch = teacher_logits.shape[0]
    loss = float(np.sum(p * (log_p - log_q)) / batch)
    return loss, (q - p) / batch


def _softmax_and_log(logits):
    """Row-wise softmax of (B, K) logits and its logarithm, from one exponential."""
    shifted = logits - logits.max(axis=1, keepdims=True)
    e = np.exp(shifted)
    total = e.sum(axis=1, keepdims=True)
    return e / total, shifted - np.log(total)


class Distilled(NamedTuple):
    """What :func:`distill_head` returns."""
    policy: Policy       # encoder + the new hidden layer (frozen), head: the new last layer
    agreement: float     # fraction of held-out observations where both heads' argmax agree
    loss: float          # the KL divergence on the held-out observations at the end


def distill_head(policy: Policy, observations: np.ndarray, hidden: int, steps: int,
                 lr: float, rng: np.random.Generator) -> Distilled:
    """Train a head with one hidden layer of ``hidden`` ReLU units to match ``policy``'s
    (discrete) head on ``observations`` (N, H, W, C), by Adam on the KL divergence.

    ``policy`` must have a :class:`ConvNet` encoder; it is not changed. The
    last ``HELD_OUT`` of the observations are only used to measure the
    agreement of the two heads' greedy actions.
    """
    if not isinstance(policy.encoder, ConvNet) or not policy.discrete:
        raise ValueError("distill_head needs a discrete policy with a ConvNet encoder")
    if hidden < 1 or steps < 1 or len(observations) < 10:
        raise ValueError(f"hidden and steps must be >= 1 and at least 10 observations given, "
                         f"got {hidden}, {steps}, {len(observations)}")
    features = np.concatenate([policy.features(observations[i:i + CHUNK])
                               for i in range(0, len(observations), CHUNK)])   # s̄, frozen
    teacher = policy.head_output(features)                                      # original logits
    n_train = len(features) - max(1, int(HELD_OUT * len(features)))
    student = MLP([features.shape[1], hidden, teacher.shape[1]], "relu", layer_norm=False)
    params = ParamVector(student.init(rng), policy.dtype)
    adam = Adam(params.vector, lr)
    for _ in range(steps):
        idx = rng.integers(0, n_train, BATCH_SIZE)
        logits, cache = student.forward(params.views, features[idx])
        _, dlogits = kl_divergence(teacher[idx], logits)
        grads, _ = student.backward(params.views, cache, dlogits)
        adam.step(params.vector, params.flat(grads))
    held_student = student.forward(params.views, features[n_train:])[0]
    agreement = float(np.mean(np.argmax(held_student, axis=1)
                              == np.argmax(teacher[n_train:], axis=1)))
    loss = kl_divergence(teacher[n_train:], held_student)[0]
    return Distilled(_freeze_hidden_layer(policy, student, params.views), agreement, loss)


def _freeze_hidden_layer(policy: Policy, student: MLP, student_params: dict) -> Policy:
    """The policy g'(o) = relu(W0ᵀ g(o) + b0), h'(s̄') = W1ᵀ s̄' + b1: the student's hidden
    layer appended to the encoder, its last layer the head."""
    encoder = policy.encoder.with_dense_layer(student.sizes[1])
    layer = len(encoder.dense_widths) - 1           # the new layer's index in the dense MLP
    enc_params = {k: v.copy() for k, v in policy.encoder_params.items()}
    enc_params[f"W{layer}"] = student_params["W0"].copy()
    enc_params[f"b{layer}"] = student_params["b0"].copy()
    head = MLP(student.sizes[1:], out_activation="identity")
    head_params = {"W0": student_params["W1"].copy(), "b0": student_params["b1"].copy()}
    return Policy(encoder, enc_params, head, head_params)
