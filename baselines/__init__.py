"""The paper's baselines: controllers, optimisers and the algorithms that join them."""
