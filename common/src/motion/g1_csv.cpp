// implemented in issue #3
