"""Small stand-ins shared by several test modules."""

from __future__ import annotations

from sklearn.tree import DecisionTreeClassifier


class NoProbaClassifier:
    """A classifier with hard decisions only (no ``predict_proba``)."""

    def fit(self, X, y):
        self.tree = DecisionTreeClassifier(random_state=0).fit(X, y)
        return self

    def predict(self, X):
        return self.tree.predict(X)
