"""Built-in prerelocation by optimisation with Drake (ReloPush-BO and ReloPush-BOSS).

`hooks` registers `drake-bo` and `drake-boss`; pydrake is imported only when one of them
solves (`program`), so listing plugins and validating tasks stay fast.
"""
