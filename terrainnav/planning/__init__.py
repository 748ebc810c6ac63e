"""The planners: sampling, utility/reward, and the agents behind one interface."""
