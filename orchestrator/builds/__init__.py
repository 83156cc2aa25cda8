"""Building what the runs fly: the five FMUs (pythonfmu; native C, FMI 2 and FMI 3, for every
platform with a compiler) and the compiled stepping loop, declared in products.py and made by
its one `ensure`. It imports nothing of orchestrator.fmi, which runs them."""
