"""One episode: the loop that runs the world, the person and the cycle tick by tick
(:mod:`~cocarry.experiments.episode.loop`), what it produced
(:mod:`~cocarry.experiments.episode.result`), its trace, its metrics, its progress watch
and where its files go. Nothing here imports a batch, a report or a figure."""

from cocarry import lazy_exports

__all__ = ["Episode", "EpisodeResult", "run_episode"]
__getattr__ = lazy_exports(
    __name__,
    {
        "Episode": "cocarry.experiments.episode.loop",
        "EpisodeResult": "cocarry.experiments.episode.result",
        "run_episode": "cocarry.experiments.episode.loop",
    },
)
