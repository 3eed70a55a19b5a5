# Shortcuts for the jobs of dev.py, which needs nothing but Python 3.11+.
.PHONY: demo test check

demo:
	python3 dev.py demo

test:
	python3 dev.py test

check:
	python3 dev.py check
