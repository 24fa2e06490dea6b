"""temper's Gymnasium environments (``temper/CoinGrasp-v0``), registered when ``temper`` is
imported with Gymnasium installed."""
