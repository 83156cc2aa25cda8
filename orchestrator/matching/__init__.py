"""The method: J and epsilon, evaluations against the target, similarity, design space, SLSQP."""
