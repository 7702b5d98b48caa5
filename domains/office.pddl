;; The office domain of Thomas, Mastrogiovanni and Baglietto, "Task-Motion Planning for
;; Navigation in Belief Space" (Fig. 2), completed with the declarations the figure leaves out.
;;
;; Semantic attachment (POPF-TIF convention, DESIGN.md section 3): a navigation action raises
;; (triggered ?from ?to) at start; the motion-cost plugin answers the indirect fluents
;; `external` (the motion cost) and `bound` (trace of the covariance on arrival), which the
;; end effects add to `act-cost` and `goal-trace`. `get` marks the cubicles whose document
;; is requested (1) or not (0).
(define (domain office)
 (:requirements :typing :durative-actions :fluents
                :universal-preconditions :disjunctive-preconditions)
 (:types robot region)
 (:predicates (robot_in ?v - robot ?r - region)
              (collected ?r - region)
              (reached ?r - region))
 (:functions (get ?r - region)
             (act-cost)
             (goal-trace)
             (external)
             (bound)
             (triggered ?from ?to - region)
             (prepared))

;; --- Fig. 2 begins: the three actions exactly as printed, with the two closing
;; --- parentheses the figure lacks restored (after goto_region and after goto_lift).
;; As printed, goto_region does not forbid ?from = ?to: a self-move is a legal action whose
;; motion cost the attachment decides (zero for a zero-length move). It is left as is,
;; since the figure must stay unchanged; search must not treat it as progress.

(:durative-action goto_region
 :parameters (?v - robot ?from ?to - region)
 :duration (= ?duration 100)
 :condition (at start (robot_in ?v ?from))
 :effect (and (at start (not (robot_in ?v ?from))) 
 (at start (increase (triggered ?from ?to) 1))
 (at end (robot_in ?v ?to)) (at end (assign (triggered ?from ?to) 0))	
 (at end (increase (act-cost) (external)))
 (at end (increase (goal-trace) (bound)))))

(:durative-action collect_document
 :parameters (?v - robot ?r - region)
 :duration (= ?duration 20)
 :condition (and (at start (robot_in ?v ?r)) (at start (> (get ?r) 0))
 (over all (robot_in ?v ?r)))
 :effect (and (at end (collected ?r))(at end (increase (act-cost) 4))))

(:durative-action goto_lift
 :parameters (?v - robot ?from ?to - region)
 :duration (= ?duration 100)
 :condition(and (at start (robot_in ?v ?from))
 (at start (=  (prepared) 1)))
 :effect (and (at start (not (robot_in ?v ?from))) 
 (at start (increase (triggered ?from ?to) 1))
 (at end (reached ?to)) (at end (assign (triggered ?from ?to) 0))	
 (at end (increase (act-cost) (external)))))

;; --- Fig. 2 ends.

;; `prepared` must become 1 once every requested document is collected. The figure tests it
;; as a numeric fluent, (= (prepared) 1), so some action has to assign it, and
;; collect_document must stay as printed, so it cannot count the documents down. One more
;; durative action therefore checks, with a single ADL precondition, that every cubicle
;; with (get ?r) > 0 has been collected. It is written `(or (<= (get ?r) 0) (collected ?r))`
;; rather than the equivalent `(imply (> (get ?r) 0) (collected ?r))` because VAL
;; (`Validate -t 0.001`) mis-evaluates the negated comparison that `imply` turns into and
;; rejects every plan that uses it; the `<=` form is accepted. It adds nothing to act-cost, so it leaves the
;; metric (and the paper's costs) unchanged; the `(= (prepared) 0)` condition keeps a
;; planner from applying it twice; its short duration keeps the makespan dominated by the
;; motions. It takes no robot argument: the check is about documents, not about who holds
;; them, and it grounds to exactly one action.
(:durative-action prepare_delivery
 :parameters ()
 :duration (= ?duration 1)
 :condition (and (at start (= (prepared) 0))
                 (at start (forall (?r - region)
                             (or (<= (get ?r) 0) (collected ?r)))))
 :effect (at end (assign (prepared) 1)))
)
