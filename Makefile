# The README's commands. Each does all set-up it needs from a fresh clone.
SHELL := /bin/bash
ENV := source tools/env.sh &&
# A DDS domain of its own per test session (ROS_DOMAIN_ID 1..79; the demo uses 80-89, the study
# 90-99, benchmarks 100-101: all inside ROS 2's safe range 0-101 on Linux), loopback only.
TEST_DOMAIN ?= $(shell echo $$(( ($$$$ % 79) + 1 )))
PYTEST_ARGS ?=

.PHONY: setup demo lint test reproduce bench clean

setup:
	@bash tools/setup.sh

demo: setup
	@$(ENV) python tools/demo.py

# ruff on every Python file of the repository (ruff.toml); part of `make test`
lint: setup
	@$(ENV) ruff check . && echo "[lint] ruff: clean"

test: setup lint
	@$(ENV) export ROS_DOMAIN_ID=$(TEST_DOMAIN) ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST && \
	  echo "[test] ROS_DOMAIN_ID=$$ROS_DOMAIN_ID" && \
	  python tools/run_tests -- $(PYTEST_ARGS)

reproduce: setup
	@$(ENV) ros2 run cooa_study reproduce

bench: setup
	@$(ENV) python tools/bench_plant && python tools/bench_engine

clean:
	rm -rf ros2_ws/build ros2_ws/install ros2_ws/log ros2_ws/.build-stamp .cache
