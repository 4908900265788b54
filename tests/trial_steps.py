"""A test helper: a trial's DRL phase and switch, the first half of ``run_method``."""


def run_to_switch(trial):
    """Play ``trial``'s DRL phase and make the switch; returns the DRL agent."""
    agent = trial.make_agent()
    trial.drl_phase(agent)
    trial.switch(agent)
    return agent
