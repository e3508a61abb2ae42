"""``python -m uc_evt_bench.hievt.train``: the AGAP offline trainer (``uc_evt_bench.hievt.agap.train``)."""

from uc_evt_bench.hievt.agap.train import main

if __name__ == "__main__":
    main()
